//! Colour and surface words of the scene language and their numbers
//! (report 5.1.3 and 5.2, with the conventions file).

use super::model::{Color, SMOOTHEST_ROUGHNESS};

/// Value names, evenly spaced from very dark 0.2 to very light 1.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueName {
    VeryLight,
    Light,
    Medium,
    Dark,
    VeryDark,
}

impl ValueName {
    pub fn value(self) -> f64 {
        match self {
            ValueName::VeryLight => 1.0,
            ValueName::Light => 0.8,
            ValueName::Medium => 0.6,
            ValueName::Dark => 0.4,
            ValueName::VeryDark => 0.2,
        }
    }
}

/// Saturation names, evenly spaced from grayish 0.3 to vivid 1.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SaturationName {
    Vivid,
    Strong,
    Moderate,
    Grayish,
}

impl SaturationName {
    pub fn saturation(self) -> f64 {
        match self {
            SaturationName::Vivid => 1.0,
            SaturationName::Strong => 0.3 + 0.7 * 2.0 / 3.0,
            SaturationName::Moderate => 0.3 + 0.7 / 3.0,
            SaturationName::Grayish => 0.3,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HueName {
    Red,
    Orange,
    Brown,
    Yellow,
    Green,
    Blue,
    Purple,
    Gray,
    Black,
    White,
}

impl HueName {
    pub fn word(self) -> &'static str {
        match self {
            HueName::Red => "red",
            HueName::Orange => "orange",
            HueName::Brown => "brown",
            HueName::Yellow => "yellow",
            HueName::Green => "green",
            HueName::Blue => "blue",
            HueName::Purple => "purple",
            HueName::Gray => "gray",
            HueName::Black => "black",
            HueName::White => "white",
        }
    }

    /// HSV of the name with the given value and saturation names applied.
    /// The caller has already rejected modifiers on black and white and a
    /// saturation name on gray.
    pub fn hsv(self, value: Option<ValueName>, saturation: Option<SaturationName>) -> [f64; 3] {
        let v = value.unwrap_or(ValueName::Medium).value();
        let s = saturation.unwrap_or(SaturationName::Vivid).saturation();
        match self {
            HueName::Red => [0.0, s, v],
            HueName::Orange => [1.0 / 12.0, s, v],
            HueName::Brown => [1.0 / 12.0, s * 0.75, v * 0.5],
            HueName::Yellow => [1.0 / 6.0, s, v],
            HueName::Green => [1.0 / 3.0, s, v],
            HueName::Blue => [2.0 / 3.0, s, v],
            HueName::Purple => [5.0 / 6.0, s, v],
            HueName::Gray => [0.0, 0.0, v],
            HueName::Black => [0.0, 0.0, 0.0],
            HueName::White => [0.0, 0.0, 1.0],
        }
    }
}

/// Smith's hexcone (1978): HSV in [0, 1]^3 to linear RGB.
pub fn hsv_to_rgb(hue: f64, saturation: f64, value: f64) -> Color {
    if saturation == 0.0 {
        return Color {
            red: value,
            green: value,
            blue: value,
        };
    }
    let sector_position = (hue.rem_euclid(1.0)) * 6.0;
    let sector = sector_position.floor();
    let fraction = sector_position - sector;
    let p = value * (1.0 - saturation);
    let q = value * (1.0 - saturation * fraction);
    let t = value * (1.0 - saturation * (1.0 - fraction));
    let (red, green, blue) = match sector as u8 {
        0 => (value, t, p),
        1 => (q, value, p),
        2 => (p, value, t),
        3 => (p, q, value),
        4 => (t, p, value),
        _ => (value, p, q),
    };
    Color { red, green, blue }
}

/// Shininess words and their K_S, from shiniest 1.0 down to dullest 0.0:
/// the lexer's words and the material's numbers in one table.
pub const SHININESS_WORDS: [(&str, f64); 6] = [
    ("shiniest", 1.0),
    ("shinier", 0.8),
    ("shiny", 0.6),
    ("dull", 0.4),
    ("duller", 0.2),
    ("dullest", 0.0),
];

/// The K_S of a shininess word.
pub fn specular_of_word(word: &str) -> Option<f64> {
    value_of_word(&SHININESS_WORDS, word)
}

/// K_D = 1 - K_S, exact in decimal for the table's tenths (0.8 gives 0.2,
/// not 0.19999999999999996).
pub fn diffuse_of_specular(specular: f64) -> f64 {
    let tenths = specular * 10.0;
    if tenths == tenths.round() {
        (10.0 - tenths) / 10.0
    } else {
        1.0 - specular
    }
}

/// Smoothness words and their Beckmann m, from smoothest 0.05 to
/// roughest 0.5.
pub const SMOOTHNESS_WORDS: [(&str, f64); 6] = [
    ("smoothest", SMOOTHEST_ROUGHNESS),
    ("smoother", 0.1),
    ("smooth", 0.2),
    ("rough", 0.3),
    ("rougher", 0.4),
    ("roughest", 0.5),
];

/// The Beckmann m of a smoothness word.
pub fn roughness_of_word(word: &str) -> Option<f64> {
    value_of_word(&SMOOTHNESS_WORDS, word)
}

/// The number a word of `table` stands for.
fn value_of_word(table: &[(&str, f64)], word: &str) -> Option<f64> {
    table
        .iter()
        .find(|(known, _)| *known == word)
        .map(|&(_, value)| value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hexcone_primaries_and_secondaries() {
        assert_eq!(
            hsv_to_rgb(0.0, 1.0, 1.0),
            Color {
                red: 1.0,
                green: 0.0,
                blue: 0.0
            }
        );
        assert_eq!(hsv_to_rgb(1.0 / 3.0, 1.0, 1.0).to_array(), [0.0, 1.0, 0.0]);
        assert_eq!(hsv_to_rgb(2.0 / 3.0, 1.0, 1.0).to_array(), [0.0, 0.0, 1.0]);
        assert_eq!(hsv_to_rgb(0.5, 1.0, 0.5).to_array(), [0.0, 0.5, 0.5]);
        assert_eq!(hsv_to_rgb(1.0 / 6.0, 0.5, 1.0).to_array(), [1.0, 1.0, 0.5]);
    }

    #[test]
    fn plain_red_is_medium_vivid() {
        assert_eq!(HueName::Red.hsv(None, None), [0.0, 1.0, 0.6]);
        let dark_grayish_blue =
            HueName::Blue.hsv(Some(ValueName::Dark), Some(SaturationName::Grayish));
        assert_eq!(dark_grayish_blue, [2.0 / 3.0, 0.3, 0.4]);
    }
}
