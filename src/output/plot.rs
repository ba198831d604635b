//! PNG plots of the standard diagnostics: line plots with axes, ticks, labels and a
//! legend, optionally with a logarithmic x axis, and scatter plots coloured by a value. Drawn
//! into an RGB raster with an 8x8 bitmap font and encoded by the `png` crate.

use font8x8::{BASIC_FONTS, UnicodeFonts};

/// An RGB colour.
pub type Colour = [u8; 3];

/// Colours of successive series.
pub const PALETTE: [Colour; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [23, 190, 207],
];

/// An RGB raster.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![255; 3 * width * height],
        }
    }

    fn set(&mut self, x: i64, y: i64, colour: Colour) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let n = 3 * (y as usize * self.width + x as usize);
            self.pixels[n..n + 3].copy_from_slice(&colour);
        }
    }

    /// A line from (x0, y0) to (x1, y1), `thickness` pixels wide (Bresenham).
    pub fn line(&mut self, from: (f64, f64), to: (f64, f64), colour: Colour, thickness: i64) {
        let (mut x0, mut y0) = (from.0.round() as i64, from.1.round() as i64);
        let (x1, y1) = (to.0.round() as i64, to.1.round() as i64);
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let mut error = dx + dy;
        let half = thickness / 2;
        for _ in 0..=(dx.max(-dy) + 1) {
            for ox in -half..=half {
                for oy in -half..=half {
                    self.set(x0 + ox, y0 + oy, colour);
                }
            }
            if x0 == x1 && y0 == y1 {
                break;
            }
            let twice = 2 * error;
            if twice >= dy {
                error += dy;
                x0 += sx;
            }
            if twice <= dx {
                error += dx;
                y0 += sy;
            }
        }
    }

    /// A filled square of side `size` centred at (x, y).
    pub fn dot(&mut self, x: f64, y: f64, size: i64, colour: Colour) {
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        for ox in -size / 2..=size / 2 {
            for oy in -size / 2..=size / 2 {
                self.set(cx + ox, cy + oy, colour);
            }
        }
    }

    /// Text with its top-left corner at (x, y), 8 x 8 pixel glyphs; `vertical` writes it upward.
    pub fn text(&mut self, x: f64, y: f64, text: &str, colour: Colour, vertical: bool) {
        for (index, character) in text.chars().enumerate() {
            let glyph = BASIC_FONTS.get(character).unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for column in 0..8 {
                    if bits & (1 << column) != 0 {
                        let (gx, gy) = (8 * index as i64 + column, row as i64);
                        let (px, py) = if vertical {
                            (x as i64 + gy, y as i64 - gx)
                        } else {
                            (x as i64 + gx, y as i64 + gy)
                        };
                        self.set(px, py, colour);
                    }
                }
            }
        }
    }

    /// The raster as PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().expect("a PNG header fits in memory");
            writer
                .write_image_data(&self.pixels)
                .expect("the raster matches its header");
        }
        out
    }
}

/// One series of a line plot.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A line plot (or, with `dots`, a scatter plot of the same axes).
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub log_x: bool,
    pub dots: bool,
    /// Measured points, drawn as dots over the lines (each with its legend entry).
    pub measured: Vec<Series>,
}

/// About five round tick values covering [low, high].
fn ticks(low: f64, high: f64) -> Vec<f64> {
    let span = high - low;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![low];
    }
    let raw = span / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|step| span / step <= 6.0)
        .unwrap_or(10.0 * magnitude);
    let first = (low / step).ceil() * step;
    (0..)
        .map(|i| first + i as f64 * step)
        .take_while(|value| *value <= high + 1e-9 * step)
        .collect()
}

fn label(value: f64) -> String {
    if value == 0.0 {
        "0".into()
    } else if value.abs() >= 1e4 || value.abs() < 1e-2 {
        format!("{value:.1e}")
    } else {
        let text = format!("{value:.3}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl LinePlot {
    /// Render to a PNG of 800 x 560 pixels.
    pub fn render(&self) -> Vec<u8> {
        let (width, height) = (800usize, 560usize);
        let mut canvas = Canvas::new(width, height);
        let (left, right, top, bottom) = (90.0, 770.0, 40.0, 490.0);
        let transform_x = |x: f64| if self.log_x { x.log10() } else { x };
        let finite: Vec<(f64, f64)> = self
            .series
            .iter()
            .chain(&self.measured)
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || *x > 0.0))
            .map(|(x, y)| (transform_x(x), y))
            .collect();
        let range = |values: &mut dyn Iterator<Item = f64>| {
            let (low, high) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
            if !low.is_finite() {
                (0.0, 1.0)
            } else if high - low < 1e-300 {
                (
                    low - 0.5 * low.abs().max(1e-12),
                    high + 0.5 * high.abs().max(1e-12),
                )
            } else {
                (low - 0.03 * (high - low), high + 0.03 * (high - low))
            }
        };
        let (x_low, x_high) = range(&mut finite.iter().map(|p| p.0));
        let (y_low, y_high) = range(&mut finite.iter().map(|p| p.1));
        let to_pixel = |x: f64, y: f64| {
            (
                left + (x - x_low) / (x_high - x_low) * (right - left),
                bottom - (y - y_low) / (y_high - y_low) * (bottom - top),
            )
        };
        let black = [0, 0, 0];
        let grey = [225, 225, 225];
        // Grid, ticks and their labels.
        let x_ticks = if self.log_x {
            (x_low.ceil() as i64..=x_high.floor() as i64)
                .map(|e| e as f64)
                .collect()
        } else {
            ticks(x_low, x_high)
        };
        for x in x_ticks {
            let (px, _) = to_pixel(x, y_low);
            canvas.line((px, top), (px, bottom), grey, 1);
            let text = if self.log_x {
                format!("1e{}", x as i64)
            } else {
                label(x)
            };
            canvas.text(
                px - 4.0 * text.len() as f64,
                bottom + 8.0,
                &text,
                black,
                false,
            );
        }
        for y in ticks(y_low, y_high) {
            let (_, py) = to_pixel(x_low, y);
            canvas.line((left, py), (right, py), grey, 1);
            let text = label(y);
            canvas.text(
                left - 8.0 - 8.0 * text.len() as f64,
                py - 4.0,
                &text,
                black,
                false,
            );
        }
        for (from, to) in [
            ((left, top), (right, top)),
            ((right, top), (right, bottom)),
            ((right, bottom), (left, bottom)),
            ((left, bottom), (left, top)),
        ] {
            canvas.line(from, to, black, 1);
        }
        canvas.text(
            0.5 * (left + right) - 4.0 * self.title.len() as f64,
            12.0,
            &self.title,
            black,
            false,
        );
        canvas.text(
            0.5 * (left + right) - 4.0 * self.x_label.len() as f64,
            bottom + 32.0,
            &self.x_label,
            black,
            false,
        );
        canvas.text(
            12.0,
            0.5 * (top + bottom) + 4.0 * self.y_label.len() as f64,
            &self.y_label,
            black,
            true,
        );
        // Series and legend.
        let measured_from = self.series.len();
        for (index, series) in self.series.iter().chain(&self.measured).enumerate() {
            let colour = PALETTE[index % PALETTE.len()];
            let dots = self.dots || index >= measured_from;
            let points: Vec<(f64, f64)> = series
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || *x > 0.0))
                .map(|&(x, y)| to_pixel(transform_x(x), y))
                .collect();
            if dots {
                for &(x, y) in &points {
                    canvas.dot(x, y, 3, colour);
                }
            } else {
                for pair in points.windows(2) {
                    canvas.line(pair[0], pair[1], colour, 2);
                }
            }
            let legend_y = top + 10.0 + 14.0 * index as f64;
            canvas.line(
                (right - 200.0, legend_y + 4.0),
                (right - 180.0, legend_y + 4.0),
                colour,
                2,
            );
            canvas.text(right - 172.0, legend_y, &series.label, black, false);
        }
        canvas.png()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(
            ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = ticks(-3.2, 17.0);
        assert_eq!(t.first(), Some(&0.0));
        assert!(t.len() >= 3 && t.len() <= 7, "{t:?}");
    }

    #[test]
    fn a_plot_encodes_as_a_png_of_its_size() {
        let plot = LinePlot {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "sin".into(),
                points: (0..100)
                    .map(|i| (i as f64, (i as f64 / 10.0).sin()))
                    .collect(),
            }],
            log_x: false,
            dots: false,
            measured: Vec::new(),
        };
        let bytes = plot.render();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (800, 560));
    }
}
