//! The rows of a run-length LIBIMG file: each row coded on its own with
//! PackBits-style packets (docs/image-files.md), so a damaged byte spoils
//! at most one row and a row never runs into the next.

/// Where and why a run-length stream is not valid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RleError {
    /// Byte offset in the row data where the problem was found.
    pub offset: usize,
    pub message: String,
}

impl std::fmt::Display for RleError {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            formatter,
            "at byte {} of the row data: {}",
            self.offset, self.message
        )
    }
}

impl std::error::Error for RleError {}

/// The longest literal and the longest run one packet carries.
const LONGEST_LITERAL: usize = 128;
const LONGEST_RUN: usize = 128;

/// Codes `pixels` (rows of `width` bytes) row by row. A control byte
/// `c <= 127` is followed by `c + 1` literal bytes; `c >= 129` by one byte
/// repeated `257 - c` times; 128 is never written. Runs of three or more
/// equal bytes, and runs of two not preceded by a pending literal, become
/// run packets; everything else is literal.
pub fn encode(pixels: &[u8], width: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(pixels.len() / 2 + 16);
    if width == 0 {
        return out;
    }
    for row in pixels.chunks(width) {
        encode_row(row, &mut out);
    }
    out
}

fn encode_row(row: &[u8], out: &mut Vec<u8>) {
    let mut literal_start = 0;
    let mut index = 0;
    let flush_literal = |out: &mut Vec<u8>, literal: &[u8]| {
        for chunk in literal.chunks(LONGEST_LITERAL) {
            out.push((chunk.len() - 1) as u8);
            out.extend_from_slice(chunk);
        }
    };
    while index < row.len() {
        let value = row[index];
        let mut run = 1;
        while index + run < row.len() && row[index + run] == value && run < LONGEST_RUN {
            run += 1;
        }
        if run >= 3 || (run == 2 && literal_start == index) {
            flush_literal(out, &row[literal_start..index]);
            out.push((257 - run) as u8);
            out.push(value);
            index += run;
            literal_start = index;
        } else {
            index += run;
        }
    }
    flush_literal(out, &row[literal_start..]);
}

/// Decodes `height` rows of `width` bytes; the data must end exactly
/// after the last row.
pub fn decode(data: &[u8], width: usize, height: usize) -> Result<Vec<u8>, RleError> {
    let total = width.checked_mul(height).ok_or_else(|| RleError {
        offset: 0,
        message: format!("{width} x {height} pixels is too large"),
    })?;
    let mut pixels = Vec::with_capacity(total);
    let mut at = 0;
    for row in 0..height {
        let row_end = pixels.len() + width;
        while pixels.len() < row_end {
            let Some(&control) = data.get(at) else {
                return Err(RleError {
                    offset: at,
                    message: format!(
                        "the data ends in row {row} of {height}: the file is truncated"
                    ),
                });
            };
            at += 1;
            match control {
                0..=127 => {
                    let count = usize::from(control) + 1;
                    let Some(literal) = data.get(at..at + count) else {
                        return Err(RleError {
                            offset: at - 1,
                            message: format!(
                                "a literal of {count} bytes runs past the end of the data in row {row}: the file is truncated"
                            ),
                        });
                    };
                    check_within_row(&pixels, count, row_end, "literal", row, at - 1)?;
                    pixels.extend_from_slice(literal);
                    at += count;
                }
                128 => {
                    return Err(RleError {
                        offset: at - 1,
                        message: "control byte 128 is not used: the data is corrupt".to_string(),
                    })
                }
                129..=255 => {
                    let count = 257 - usize::from(control);
                    let Some(&value) = data.get(at) else {
                        return Err(RleError {
                            offset: at - 1,
                            message: format!(
                                "a run in row {row} has no value byte: the file is truncated"
                            ),
                        });
                    };
                    check_within_row(&pixels, count, row_end, "run", row, at - 1)?;
                    pixels.resize(pixels.len() + count, value);
                    at += 1;
                }
            }
        }
    }
    if at != data.len() {
        return Err(RleError {
            offset: at,
            message: format!("{} bytes follow the last row", data.len() - at),
        });
    }
    Ok(pixels)
}

/// A packet (`packet` in messages) of `count` bytes that starts at
/// `offset` must end within row `row`, which ends at pixel `row_end`: rows
/// are coded apart.
fn check_within_row(
    pixels: &[u8],
    count: usize,
    row_end: usize,
    packet: &str,
    row: usize,
    offset: usize,
) -> Result<(), RleError> {
    if pixels.len() + count > row_end {
        return Err(RleError {
            offset,
            message: format!("a {packet} of {count} bytes runs past the end of row {row}"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_built_row() {
        // Five 7s; two 9s at a packet start (a run); 1 2 and two 3s after
        // them (the pair stays in the pending literal).
        let row = [7, 7, 7, 7, 7, 9, 9, 1, 2, 3, 3];
        let coded = encode(&row, row.len());
        assert_eq!(coded, vec![252, 7, 255, 9, 3, 1, 2, 3, 3]);
        assert_eq!(decode(&coded, row.len(), 1).unwrap(), row);
    }

    #[test]
    fn long_runs_and_literals_split_into_packets() {
        let mut row = vec![4u8; 300];
        row.extend((0..300).map(|i| (i % 251) as u8));
        let coded = encode(&row, row.len());
        assert_eq!(decode(&coded, row.len(), 1).unwrap(), row);
        // 300 = 128 + 128 + 44: three run packets of two bytes each.
        assert_eq!(&coded[..6], &[129, 4, 129, 4, 213, 4]);
    }

    #[test]
    fn rows_are_coded_apart() {
        let pixels = [5u8; 8];
        let coded = encode(&pixels, 4);
        assert_eq!(coded, vec![253, 5, 253, 5]);
        assert_eq!(decode(&coded, 4, 2).unwrap(), pixels);
        assert!(decode(&coded, 8, 1).is_ok());
        // A run that would cross a row boundary is corrupt.
        assert!(decode(&[249, 5], 4, 2).is_err());
    }

    #[test]
    fn damage_is_reported() {
        let coded = encode(&[1, 2, 3, 4, 4, 4, 4], 7);
        for cut in 0..coded.len() {
            let error = decode(&coded[..cut], 7, 1).unwrap_err();
            assert!(error.message.contains("truncated"), "{error}");
        }
        let mut extra = coded.clone();
        extra.push(0);
        assert!(decode(&extra, 7, 1).unwrap_err().message.contains("follow"));
        assert!(decode(&[128, 0], 1, 1).unwrap_err().message.contains("128"));
    }
}
