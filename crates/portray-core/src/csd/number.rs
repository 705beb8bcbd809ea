/// Formats a float so that reading it back gives the same bits, as briefly
/// as possible: plain decimals for everyday magnitudes, exponent form for
/// the very large and very small.
pub fn format_number(value: f64) -> String {
    if value == 0.0 {
        return "0".into();
    }
    if value.is_infinite() {
        return if value > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let magnitude = value.abs();
    if (1e-4..1e15).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::format_number;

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
