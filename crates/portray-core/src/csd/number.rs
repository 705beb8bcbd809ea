use std::io::Write;

/// Formats a float so that reading it back gives the same bits, as briefly
/// as possible: plain decimals for everyday magnitudes, exponent form for
/// the very large and very small.
#[cfg(test)]
pub fn format_number(value: f64) -> String {
    let mut text = Vec::with_capacity(24);
    push_number(&mut text, value);
    // Only ASCII digits, signs, points and `e` are ever pushed.
    String::from_utf8(text).unwrap_or_default()
}

/// Appends [`format_number`]'s text for `value` to `out`, allocating
/// nothing (a compiled scene has tens of millions of numbers).
pub fn push_number(out: &mut Vec<u8>, value: f64) {
    if value == 0.0 {
        out.push(b'0');
        return;
    }
    if value.is_infinite() {
        out.extend_from_slice(if value > 0.0 { b"inf" } else { b"-inf" });
        return;
    }
    let magnitude = value.abs();
    if !(1e-4..1e15).contains(&magnitude) {
        // Writing to a `Vec` cannot fail.
        let _ = write!(out, "{value:e}");
    } else if !push_short(out, value) {
        let _ = write!(out, "{value}");
    }
}

/// Decimals tried by [`push_short`]: most numbers in a scene were typed
/// with a few, or are sums of such.
const SHORT_DECIMALS: usize = 6;

/// Pushes `value` (of magnitude in 1e-4 to 1e15) as Rust's `{}` would, when
/// that is a decimal of at most [`SHORT_DECIMALS`] places, and says
/// whether it did; `{}` takes about five times as long.
///
/// With `k` places, the first `k` from 0 up at which some `m / 10^k` reads
/// back as `value` gives the shortest form, since fewer places are fewer
/// digits. Reading it back is one division: `m` (at most 2^53) and `10^k`
/// are exact doubles, and a correctly rounded quotient is the correctly
/// rounded decimal (Clinger's fast path, as `parse_number` reads it).
/// Where a neighbour `m ± 1` reads back as `value` too, `{}` picks the one
/// nearest the value: those few are left to it.
fn push_short(out: &mut Vec<u8>, value: f64) -> bool {
    const EXACT_INTEGERS: f64 = 9_007_199_254_740_992.0; // 2^53
    let magnitude = value.abs();
    // A decimal of at most six places times 10^6 is an integer but for a
    // few units in its last place: most other values (the 17-digit
    // entries of inverse matrices) are refused here at once rather than
    // after seven tries. Refusing is always safe: `{}` writes the value.
    let most = magnitude * POWERS_OF_TEN[SHORT_DECIMALS];
    if most < EXACT_INTEGERS {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let nearest = (most + 0.5) as u64;
        #[allow(clippy::cast_precision_loss)]
        let off = (most - nearest as f64).abs();
        if off > 1e-9 + most * 1e-15 {
            return false;
        }
    }
    for (places, &scale) in POWERS_OF_TEN.iter().enumerate().take(SHORT_DECIMALS + 1) {
        // The nearest integer, near enough: whichever `m` is taken, it is
        // used only if it reads back as `value`. (A cast, not `round`,
        // which is a library call.)
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let digits = (magnitude * scale + 0.5) as u64;
        #[allow(clippy::cast_precision_loss)]
        let scaled = digits as f64;
        if scaled >= EXACT_INTEGERS {
            return false;
        }
        if scaled / scale != magnitude {
            continue;
        }
        if (scaled - 1.0) / scale == magnitude || (scaled + 1.0) / scale == magnitude {
            return false;
        }
        if places > 0 && digits % 10 == 0 {
            return false;
        }
        if value < 0.0 {
            out.push(b'-');
        }
        let unit = 10u64.pow(places as u32);
        push_integer(out, digits / unit);
        if places > 0 {
            out.push(b'.');
            let fraction = digits % unit;
            let mut text = [b'0'; SHORT_DECIMALS];
            let mut rest = fraction;
            for at in (0..places).rev() {
                text[at] = b'0' + (rest % 10) as u8;
                rest /= 10;
            }
            out.extend_from_slice(&text[..places]);
        }
        return true;
    }
    false
}

fn push_integer(out: &mut Vec<u8>, mut value: u64) {
    let mut text = [0u8; 20];
    let mut at = text.len();
    loop {
        at -= 1;
        text[at] = b'0' + (value % 10) as u8;
        value /= 10;
        if value == 0 {
            break;
        }
    }
    out.extend_from_slice(&text[at..]);
}

/// Reads a field in the `.csd`'s number syntax, `-?D+(\.D+)?([eE][+-]?D+)?`
/// or `inf` and `-inf`; `None` for anything else (no `+5`, `.5`, `nan`).
///
/// The value is exactly `field.parse::<f64>()`'s: where the digits make an
/// integer of at most 2^53 and the power of ten is at most 22 either way,
/// both are exact doubles and one correctly rounded multiply or divide
/// gives the correctly rounded result (Clinger's fast path), which is what
/// most of a compiler's numbers are; the rest go to `str::parse`.
pub fn parse_number(field: &str) -> Option<f64> {
    let bytes = field.as_bytes();
    // The compiler's matrices are mostly zeros.
    if bytes == b"0" {
        return Some(0.0);
    }
    let (negative, unsigned) = match bytes {
        [b'-', rest @ ..] => (true, rest),
        _ => (false, bytes),
    };
    if unsigned == b"inf" {
        return Some(if negative {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        });
    }
    let mut at = 0;
    let mut mantissa: u64 = 0;
    // Digits taken into `mantissa`; past 19 it could overflow.
    let mut taken = 0usize;
    let mut digits = |at: &mut usize, mantissa: &mut u64| {
        let start = *at;
        while let Some(&byte) = unsigned.get(*at) {
            if !byte.is_ascii_digit() {
                break;
            }
            *mantissa = mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(byte - b'0'));
            *at += 1;
        }
        taken += *at - start;
        *at - start
    };
    if digits(&mut at, &mut mantissa) == 0 {
        return None;
    }
    let mut fraction = 0;
    if unsigned.get(at) == Some(&b'.') {
        at += 1;
        fraction = digits(&mut at, &mut mantissa);
        if fraction == 0 {
            return None;
        }
    }
    let mut exponent: i64 = 0;
    let mut exponent_digits = 0;
    if matches!(unsigned.get(at), Some(b'e' | b'E')) {
        at += 1;
        let exponent_negative = match unsigned.get(at) {
            Some(b'-') => {
                at += 1;
                true
            }
            Some(b'+') => {
                at += 1;
                false
            }
            _ => false,
        };
        while let Some(&byte) = unsigned.get(at) {
            if !byte.is_ascii_digit() {
                break;
            }
            exponent = (exponent * 10 + i64::from(byte - b'0')).min(1 << 40);
            exponent_digits += 1;
            at += 1;
        }
        if exponent_digits == 0 {
            return None;
        }
        if exponent_negative {
            exponent = -exponent;
        }
    }
    if at != unsigned.len() {
        return None;
    }
    // `fraction` is at most the field's length, far inside i64.
    let power = exponent - fraction as i64;
    if taken <= 19 && mantissa <= 1 << 53 && (-22..=22).contains(&power) {
        // Exact: an integer of at most 2^53 converts without rounding.
        #[allow(clippy::cast_precision_loss)]
        let whole = mantissa as f64;
        let scale = POWERS_OF_TEN[power.unsigned_abs() as usize];
        let magnitude = if power >= 0 {
            whole * scale
        } else {
            whole / scale
        };
        return Some(if negative { -magnitude } else { magnitude });
    }
    field.parse::<f64>().ok()
}

/// 10^0 to 10^22, each exactly a double.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

#[cfg(test)]
mod tests {
    use super::{format_number, parse_number};

    /// The number syntax of docs/csd-format.md, as the reader checked it
    /// before `parse_number` (which must agree with it everywhere).
    fn is_number_syntax(field: &str) -> bool {
        let unsigned = field.strip_prefix('-').unwrap_or(field);
        if unsigned == "inf" {
            return true;
        }
        let (mantissa, exponent) = match unsigned.find(['e', 'E']) {
            Some(at) => (&unsigned[..at], Some(&unsigned[at + 1..])),
            None => (unsigned, None),
        };
        let digits =
            |text: &str| !text.is_empty() && text.bytes().all(|byte| byte.is_ascii_digit());
        let mantissa_ok = match mantissa.split_once('.') {
            Some((whole, fraction)) => digits(whole) && digits(fraction),
            None => digits(mantissa),
        };
        let exponent_ok =
            exponent.is_none_or(|text| digits(text.strip_prefix(['+', '-']).unwrap_or(text)));
        mantissa_ok && exponent_ok
    }

    fn old_parse(field: &str) -> Option<f64> {
        if is_number_syntax(field) {
            field.parse().ok()
        } else {
            None
        }
    }

    fn same(field: &str) {
        let new = parse_number(field).map(f64::to_bits);
        let old = old_parse(field).map(f64::to_bits);
        assert_eq!(new, old, "{field:?}");
    }

    #[test]
    fn parses_as_str_parse_does() {
        for field in [
            "0",
            "-0",
            "0.0",
            "-0.0",
            "1",
            "-1",
            "5000",
            "1e-7",
            "1E7",
            "1e+7",
            "1e30",
            "1e-30",
            "9007199254740992",
            "9007199254740993",
            "18446744073709551615",
            "18446744073709551616",
            "99999999999999999999",
            "0.1",
            "0.30000000000000004",
            "6.123233995736766e-17",
            "4.9e-324",
            "5e-324",
            "2.4e-324",
            "2.5e-324",
            "1e-400",
            "-1e-400",
            "2.2250738585072014e-308",
            "2.225073858507201e-308",
            "1.7976931348623157e308",
            "1.7976931348623159e308",
            "1e309",
            "inf",
            "-inf",
            "1e22",
            "1e23",
            "123456789e-22",
            "123456789e-23",
            "0.000000000000000000000000001",
            "1.000000000000000000000000001",
            "0e999999999999999999999",
            "1e-99999999999999999999",
            "",
            "-",
            "+5",
            ".5",
            "5.",
            "5.e3",
            "5e",
            "5e+",
            "5e-",
            "--5",
            "-inf5",
            "infinity",
            "nan",
            "NaN",
            "0x1p3",
            "5_000",
            "1.2.3",
            "1e5.5",
            "1e5e5",
            " 5",
            "5 ",
            "-+5",
            "1ee5",
            "١",
            "5\u{0}",
        ] {
            same(field);
        }
    }

    #[test]
    fn parses_random_fields_as_str_parse_does() {
        // A seeded splitmix64: fields of digits, points, signs and
        // exponents, valid and not, short and long.
        let mut state: u64 = 0x2026_1218;
        let mut next = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let alphabet = b"0123456789012345678901234567890123456789.-+eE";
        for round in 0..400_000 {
            let value = f64::from_bits(next());
            let field = match round % 4 {
                // Any double as the writer prints it, and in Rust's two forms.
                0 => super::format_number(value),
                1 => format!("{value:e}"),
                2 => format!("{:.*}", (next() % 25) as usize, value),
                _ => {
                    let length = 1 + (next() % 30) as usize;
                    (0..length)
                        .map(|_| char::from(alphabet[(next() % alphabet.len() as u64) as usize]))
                        .collect()
                }
            };
            same(&field);
        }
    }

    /// The short form agrees with Rust's `{}` (which the text form has
    /// always been written with) on every kind of number: typed decimals,
    /// their sums and quotients, halves at every place, and any double.
    #[test]
    fn formats_as_rust_does() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let check = |value: f64| {
            let magnitude = value.abs();
            let expected = if value == 0.0 {
                "0".to_string()
            } else if value.is_infinite() || (1e-4..1e15).contains(&magnitude) {
                format!("{value}")
            } else {
                format!("{value:e}")
            };
            assert_eq!(format_number(value), expected, "{:#x}", value.to_bits());
        };
        for round in 0..3_000_000u64 {
            let places = (next() % 9) as i32;
            let digits = next() % 10u64.pow(1 + (next() % 15) as u32);
            let typed = digits as f64 / 10f64.powi(places);
            let sign = if next() % 2 == 0 { 1.0 } else { -1.0 };
            let value = match round % 6 {
                0 => typed,
                1 => typed + (next() % 1000) as f64 / 1000.0,
                2 => 1.0 / typed,
                3 => (digits as f64 + 0.5) / 10f64.powi(places),
                4 => f64::from_bits(next()),
                _ => f64::from_bits(next() >> 2 | 0x3f00_0000_0000_0000),
            };
            check(sign * value);
            check(sign * f64::from_bits(value.to_bits().wrapping_add(1)));
            check(sign * f64::from_bits(value.to_bits().wrapping_sub(1)));
        }
        for power in -6..17 {
            let value = 10f64.powi(power);
            check(value);
            check(f64::from_bits(value.to_bits() + 1));
            check(f64::from_bits(value.to_bits() - 1));
        }
    }

    #[test]
    fn numbers_round_trip_exactly() {
        for value in [
            0.1,
            -0.0,
            5000.0,
            1.0 / 3.0,
            6.123e-17,
            1e300,
            -2.5e-8,
            1e15,
            123456.789,
            f64::MIN_POSITIVE,
        ] {
            let text = format_number(value);
            let back: f64 = text.parse().expect("parses");
            assert_eq!(
                back.to_bits(),
                if value == 0.0 {
                    0.0f64.to_bits()
                } else {
                    value.to_bits()
                },
                "{text}"
            );
        }
        assert_eq!(format_number(5000.0), "5000");
        assert_eq!(format_number(1e-7), "1e-7");
    }
}
