//! Mapping full-colour pixels to the entries of a colour table, as an
//! 8-bit frame buffer with a colour lookup table shows them: the nearest
//! entry, or Floyd-Steinberg error diffusion.

/// The entry of `palette` nearest to `color` (squared Euclidean distance;
/// the lowest index wins a tie, so results never depend on anything else).
#[inline]
pub fn nearest_entry(color: [f32; 3], palette: &[[f32; 3]]) -> u8 {
    let mut best = (f32::INFINITY, 0usize);
    for (index, entry) in palette.iter().enumerate() {
        let d = [
            color[0] - entry[0],
            color[1] - entry[1],
            color[2] - entry[2],
        ];
        let distance = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if distance < best.0 {
            best = (distance, index);
        }
    }
    best.1 as u8
}

/// The nearest entry for each colour. `palette` has 1 to 256 entries.
pub fn nearest_entries(colors: &[[f32; 3]], palette: &[[f32; 3]]) -> Vec<u8> {
    colors
        .iter()
        .map(|&color| nearest_entry(color, palette))
        .collect()
}

/// Floyd-Steinberg error diffusion (weights 7, 3, 5, 1 over 16) on rows of
/// `width` pixels, in serpentine order (odd rows right to left) so that the
/// error does not pile up into diagonal streaks. Each pixel takes the
/// nearest entry to its value plus the error diffused into it.
pub fn error_diffusion(pixels: &[[f32; 3]], width: usize, palette: &[[f32; 3]]) -> Vec<u8> {
    if width == 0 || pixels.is_empty() {
        return Vec::new();
    }
    ErrorDiffusion::new(width).rows(pixels, palette)
}

/// Error diffusion of a picture that comes a band of rows at a time: the
/// error carried into the next row is kept between bands, and the rows
/// are counted from the picture's top, so the bands' indices are those of
/// [`error_diffusion`] over the whole picture.
#[derive(Debug, Clone)]
pub struct ErrorDiffusion {
    width: usize,
    row: usize,
    // The error carried into the current row (one slot to the right, so
    // that the neighbours of column 0 and of the last column exist).
    current: Vec<[f32; 3]>,
}

impl ErrorDiffusion {
    /// Diffusion over rows of `width` pixels, from the picture's top.
    pub fn new(width: usize) -> Self {
        Self {
            width,
            row: 0,
            current: vec![[0f32; 3]; width + 2],
        }
    }

    /// The width of the picture's rows.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The indices of the next whole rows of `pixels` (a multiple of the
    /// width).
    pub fn rows(&mut self, pixels: &[[f32; 3]], palette: &[[f32; 3]]) -> Vec<u8> {
        let width = self.width;
        if width == 0 {
            return Vec::new();
        }
        let height = pixels.len() / width;
        let mut indices = vec![0u8; height * width];
        let mut next = vec![[0f32; 3]; width + 2];
        for band_row in 0..height {
            let reverse = (self.row + band_row) % 2 == 1;
            let current = &mut self.current;
            for step in 0..width {
                let column = if reverse { width - 1 - step } else { step };
                let at = band_row * width + column;
                let slot = column + 1;
                let wanted = [
                    pixels[at][0] + current[slot][0],
                    pixels[at][1] + current[slot][1],
                    pixels[at][2] + current[slot][2],
                ];
                let index = nearest_entry(wanted, palette);
                indices[at] = index;
                let chosen = palette[index as usize];
                let error = [
                    wanted[0] - chosen[0],
                    wanted[1] - chosen[1],
                    wanted[2] - chosen[2],
                ];
                let (ahead, behind) = if reverse {
                    (slot - 1, slot + 1)
                } else {
                    (slot + 1, slot - 1)
                };
                for channel in 0..3 {
                    let e = error[channel];
                    current[ahead][channel] += e * (7.0 / 16.0);
                    next[behind][channel] += e * (3.0 / 16.0);
                    next[slot][channel] += e * (5.0 / 16.0);
                    next[ahead][channel] += e * (1.0 / 16.0);
                }
            }
            std::mem::swap(&mut self.current, &mut next);
            next.iter_mut().for_each(|error| *error = [0.0; 3]);
        }
        self.row += height;
        indices
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_diffuse_as_the_whole_picture_does() {
        let width = 7;
        let pixels: Vec<[f32; 3]> = (0..width * 11)
            .map(|i| {
                let v = ((i * 37) % 251) as f32;
                [v, 255.0 - v, (v * 3.0) % 255.0]
            })
            .collect();
        let palette = [
            [0.0, 0.0, 0.0],
            [255.0, 255.0, 255.0],
            [255.0, 0.0, 0.0],
            [0.0, 0.0, 255.0],
        ];
        let whole = error_diffusion(&pixels, width, &palette);
        for band in 1..12 {
            let mut diffusion = ErrorDiffusion::new(width);
            let banded: Vec<u8> = pixels
                .chunks(band * width)
                .flat_map(|rows| diffusion.rows(rows, &palette))
                .collect();
            assert_eq!(banded, whole, "bands of {band} rows");
        }
    }

    #[test]
    fn nearest_prefers_the_lowest_index_on_ties() {
        let palette = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 0.0, 0.0]];
        assert_eq!(nearest_entry([9.0, 0.0, 0.0], &palette), 1);
        assert_eq!(nearest_entry([5.0, 0.0, 0.0], &palette), 0);
    }

    #[test]
    fn diffusion_keeps_the_mean() {
        // A flat 30% grey on black and white entries comes out 30% white.
        let palette = [[0.0, 0.0, 0.0], [255.0, 255.0, 255.0]];
        let pixels = vec![[76.5f32; 3]; 64 * 64];
        let indices = error_diffusion(&pixels, 64, &palette);
        let white = indices.iter().filter(|&&index| index == 1).count();
        let fraction = white as f64 / indices.len() as f64;
        assert!((fraction - 0.3).abs() < 0.01, "{fraction}");
    }

    #[test]
    fn colours_in_the_palette_stay_exact() {
        let palette = [[0.0, 0.0, 0.0], [51.0, 102.0, 255.0], [255.0, 0.0, 0.0]];
        let pixels: Vec<[f32; 3]> = (0..90).map(|i| palette[i % 3]).collect();
        let indices = error_diffusion(&pixels, 9, &palette);
        assert!(indices
            .iter()
            .enumerate()
            .all(|(i, &index)| index as usize == i % 3));
    }
}
