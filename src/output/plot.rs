//! PNG figures of the standard diagnostics: line plots with axes, ticks, labels and a legend
//! (optionally a logarithmic x axis, and measured points over the model's lines), and the
//! grain view, a scatter plot coloured by a value with its colour bar. Drawn by `plotters`
//! into an RGB raster, with text in the DejaVu Sans font embedded in the program
//! (`assets/fonts/`, so no system font is needed), and encoded by the `png` crate.

use plotters::coord::Shift;
use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The embedded font, and the family name the figures ask for.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Size of every figure (pixels).
pub const WIDTH: u32 = 900;
pub const HEIGHT: u32 = 620;

/// An RGB colour.
pub type Colour = [u8; 3];

/// Colours of successive series (the "tab10" cycle).
pub const PALETTE: [Colour; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [23, 190, 207],
];

/// Register the embedded font with `plotters`, once per process. Returns false if it did not
/// parse (a test makes sure it does).
fn font_ready() -> bool {
    static READY: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *READY.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok())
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

/// Points coloured by a value, with a colour bar: the grain view.
pub struct ColouredScatter {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The colour bar's label (the value and its unit).
    pub value_label: String,
    /// (x, y, value) of every point.
    pub points: Vec<(f64, f64, f64)>,
}

/// [low, high] of `values` widened by 3 % each side, or a unit-free span around a single value
/// ((0, 1) when there is none).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (low, high) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if !low.is_finite() {
        (0.0, 1.0)
    } else if high - low < 1e-300 {
        let half = 0.5 * low.abs().max(1e-12);
        (low - half, high + half)
    } else {
        (low - 0.03 * (high - low), high + 0.03 * (high - low))
    }
}

/// A tick label: at most four significant digits, scientific notation outside 0.01-10^4.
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

/// The perceptually uniform "viridis" colour map at `fraction` in [0, 1] (linear between
/// nine of its samples).
pub fn viridis(fraction: f64) -> Colour {
    const SAMPLES: [Colour; 9] = [
        [68, 1, 84],
        [71, 45, 123],
        [59, 82, 139],
        [44, 114, 142],
        [33, 145, 140],
        [40, 174, 128],
        [94, 201, 98],
        [173, 220, 48],
        [253, 231, 37],
    ];
    let position = fraction.clamp(0.0, 1.0) * (SAMPLES.len() - 1) as f64;
    let below = (position.floor() as usize).min(SAMPLES.len() - 2);
    let weight = position - below as f64;
    let mix = |a: u8, b: u8| (a as f64 + weight * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (SAMPLES[below], SAMPLES[below + 1]);
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

fn rgb(colour: Colour) -> RGBColor {
    RGBColor(colour[0], colour[1], colour[2])
}

/// Draw into a white raster of the figure size and encode it as PNG.
fn render_with(
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    if !font_ready() {
        return Err("the embedded font does not parse".into());
    }
    let mut pixels = vec![255u8; 3 * (WIDTH * HEIGHT) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|error| error.to_string())?;
    }
    encode_png(&pixels, WIDTH, HEIGHT)
}

/// An RGB raster as PNG bytes.
fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|error| error.to_string())?;
        writer
            .write_image_data(pixels)
            .map_err(|error| error.to_string())?;
    }
    Ok(out)
}

/// The chart of every figure on `area`: its title, the axes with their (x, y) labels, a light
/// grid and short tick labels, x on `x_axis` and y over `y_range`.
fn labelled_chart<'a, 'b, X>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    (title, x_label, y_label): (&str, &str, &str),
    x_axis: X,
    y_range: std::ops::Range<f64>,
) -> Result<
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X::CoordDescType, RangedCoordf64>>,
    String,
>
where
    X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let failed = |error: DrawingAreaErrorKind<_>| error.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 22))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x_axis, y_range)
        .map_err(failed)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .x_label_formatter(&|x| label(*x))
        .y_label_formatter(&|y| label(*y))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(failed)?;
    Ok(chart)
}

impl LinePlot {
    /// The finite points of every series (positive x on a log axis).
    fn finite_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series
            .iter()
            .chain(&self.measured)
            .flat_map(|series| series.points.iter().copied())
            .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0))
    }

    /// Render to a PNG of `WIDTH` x `HEIGHT` pixels.
    pub fn render(&self) -> Result<Vec<u8>, String> {
        let y_range = padded_range(self.finite_points().map(|p| p.1));
        if self.log_x {
            let (low, high) = self
                .finite_points()
                .fold((f64::INFINITY, 0.0_f64), |(l, h), (x, _)| {
                    (l.min(x), h.max(x))
                });
            let (low, high) = if low.is_finite() && high > low {
                (low / 1.1, high * 1.1)
            } else {
                (1.0, 10.0)
            };
            render_with(|root| self.draw((low..high).log_scale(), y_range, root))
        } else {
            let x_range = padded_range(self.finite_points().map(|p| p.0));
            render_with(|root| self.draw(x_range.0..x_range.1, y_range, root))
        }
    }

    /// Axes, grid, series and legend on `root`, with x on `x_axis`.
    fn draw<X>(
        &self,
        x_axis: X,
        (y_low, y_high): (f64, f64),
        root: &DrawingArea<BitMapBackend, Shift>,
    ) -> Result<(), String>
    where
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let failed = |error: DrawingAreaErrorKind<_>| error.to_string();
        root.fill(&WHITE).map_err(failed)?;
        let labels = (
            self.title.as_str(),
            self.x_label.as_str(),
            self.y_label.as_str(),
        );
        let mut chart = labelled_chart(root, labels, x_axis, y_low..y_high)?;
        let measured_from = self.series.len();
        for (index, series) in self.series.iter().chain(&self.measured).enumerate() {
            let colour = rgb(PALETTE[index % PALETTE.len()]);
            let points = series
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0));
            let legend = if self.dots || index >= measured_from {
                chart
                    .draw_series(points.map(|p| Circle::new(p, 3, colour.filled())))
                    .map_err(failed)?
            } else {
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(failed)?
            };
            legend.label(&series.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        }
        if !self.series.is_empty() || !self.measured.is_empty() {
            chart
                .configure_series_labels()
                .label_font((FAMILY, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(failed)?;
        }
        Ok(())
    }
}

/// Empty rows below a [`RatioChart`]'s checks, where its legend goes.
const LEGEND_ROWS: f64 = 2.0;

/// Ratios of model to measurement, one row per named check, on a logarithmic axis: each model
/// its own series of dots, the bands of agreement as vertical lines (the validation summary).
/// A ratio at or below zero (the wrong sign) is drawn as a cross at the axis's low end.
pub struct RatioChart {
    pub title: String,
    /// The checks' names, bottom to top (row i at height i).
    pub rows: Vec<String>,
    /// Each model's ratios as (row, model / measured).
    pub series: Vec<Series>,
    /// Ratios drawn as vertical reference lines (1 and the band's edges).
    pub guides: Vec<f64>,
}

/// The ratios 1, 2 and 5 times the powers of ten between `low` and `high`: the ticks of a
/// logarithmic ratio axis.
fn ratio_ticks(low: f64, high: f64) -> Vec<f64> {
    (-3..=3)
        .flat_map(|power| [1.0, 2.0, 5.0].map(|step| step * 10f64.powi(power)))
        .filter(|tick| (low..=high).contains(tick))
        .collect()
}

impl RatioChart {
    /// The ratio axis: the positive ratios and the guides, widened by a factor 1.5, at least
    /// from 0.2 to 5.
    fn ratio_range(&self) -> (f64, f64) {
        let positive = self
            .series
            .iter()
            .flat_map(|series| series.points.iter().map(|p| p.1))
            .chain(self.guides.iter().copied())
            .filter(|r| r.is_finite() && *r > 0.0);
        let (low, high) = positive.fold((0.2_f64, 5.0_f64), |(l, h), r| {
            (l.min(r / 1.5), h.max(r * 1.5))
        });
        (low, high)
    }

    /// The finite points of series `index` as (ratio, row), side by side within a row: each
    /// series a little higher than the last.
    fn plotted_points(&self, index: usize) -> Vec<(f64, f64)> {
        let offset = 0.15 * (index as f64 - 0.5 * (self.series.len() as f64 - 1.0));
        self.series[index]
            .points
            .iter()
            .filter(|(_, ratio)| ratio.is_finite())
            .map(|&(row, ratio)| (ratio, row + offset))
            .collect()
    }

    /// Render to a PNG of `WIDTH` x `HEIGHT` pixels.
    pub fn render(&self) -> Result<Vec<u8>, String> {
        let (low, high) = self.ratio_range();
        let rows = self.rows.len().max(1) as f64;
        let names = self.rows.clone();
        render_with(|root| {
            let failed = |error: DrawingAreaErrorKind<_>| error.to_string();
            root.fill(&WHITE).map_err(failed)?;
            let name_of = move |y: &f64| {
                let index = y.round();
                if (y - index).abs() < 1e-6 && index >= 0.0 {
                    names.get(index as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            let mut chart = ChartBuilder::on(root)
                .caption(&self.title, (FAMILY, 22))
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(185)
                .build_cartesian_2d(
                    (low..high)
                        .log_scale()
                        .with_key_points(ratio_ticks(low, high)),
                    -LEGEND_ROWS - 0.5..rows - 0.5,
                )
                .map_err(failed)?;
            chart
                .configure_mesh()
                .x_desc("model / measured")
                .label_style((FAMILY, 13))
                .axis_desc_style((FAMILY, 17))
                .x_label_formatter(&|x| label(*x))
                .y_labels(self.rows.len() + LEGEND_ROWS as usize)
                .y_label_formatter(&name_of)
                .light_line_style(RGBColor(238, 238, 238))
                .draw()
                .map_err(failed)?;
            for guide in &self.guides {
                chart
                    .draw_series(LineSeries::new(
                        [(*guide, -LEGEND_ROWS - 0.5), (*guide, rows - 0.5)],
                        guide_style(*guide),
                    ))
                    .map_err(failed)?;
            }
            for (index, series) in self.series.iter().enumerate() {
                let colour = rgb(PALETTE[index % PALETTE.len()]);
                let points = self.plotted_points(index);
                chart
                    .draw_series(
                        points
                            .iter()
                            .filter(|(ratio, _)| *ratio > 0.0)
                            .map(|&p| Circle::new(p, 5, colour.filled())),
                    )
                    .map_err(failed)?
                    .label(&series.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
                chart
                    .draw_series(
                        points
                            .iter()
                            .filter(|(ratio, _)| *ratio <= 0.0)
                            .map(|&(_, row)| Cross::new((low, row), 6, colour.stroke_width(2))),
                    )
                    .map_err(failed)?;
            }
            chart
                .configure_series_labels()
                .label_font((FAMILY, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .draw()
                .map_err(failed)?;
            Ok(())
        })
    }
}

/// The line of a guide ratio: the one of equality (1) bold and black, the others thin and grey.
fn guide_style(guide: f64) -> ShapeStyle {
    if (guide - 1.0).abs() < 1e-12 {
        BLACK.stroke_width(2)
    } else {
        RGBColor(150, 150, 150).stroke_width(1)
    }
}

impl ColouredScatter {
    /// The range of the values (a unit span around a single value).
    fn value_range(&self) -> (f64, f64) {
        let (low, high) = self
            .points
            .iter()
            .map(|p| p.2)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        if !low.is_finite() {
            (0.0, 1.0)
        } else if high - low < 1e-300 {
            (low - 0.5, high + 0.5)
        } else {
            (low, high)
        }
    }

    /// Render to a PNG of `WIDTH` x `HEIGHT` pixels: the points on the left, the colour bar on
    /// the right.
    pub fn render(&self) -> Result<Vec<u8>, String> {
        render_with(|root| {
            let failed = |error: DrawingAreaErrorKind<_>| error.to_string();
            root.fill(&WHITE).map_err(failed)?;
            let (plot, bar) = root.split_horizontally(WIDTH - 130);
            let (value_low, value_high) = self.value_range();
            let fraction = |v: f64| (v - value_low) / (value_high - value_low);
            let x_range = padded_range(self.points.iter().map(|p| p.0));
            let y_range = padded_range(self.points.iter().map(|p| p.1));
            let labels = (
                self.title.as_str(),
                self.x_label.as_str(),
                self.y_label.as_str(),
            );
            let x_axis = x_range.0..x_range.1;
            let mut chart = labelled_chart(&plot, labels, x_axis, y_range.0..y_range.1)?;
            chart
                .draw_series(self.points.iter().map(|&(x, y, value)| {
                    Circle::new((x, y), 3, rgb(viridis(fraction(value))).filled())
                }))
                .map_err(failed)?;
            let mut scale = ChartBuilder::on(&bar)
                .margin_top(50)
                .margin_bottom(62)
                .margin_right(8)
                .y_label_area_size(0)
                .right_y_label_area_size(72)
                .build_cartesian_2d(0.0..1.0, value_low..value_high)
                .map_err(failed)?;
            scale
                .configure_mesh()
                .disable_x_mesh()
                .disable_y_mesh()
                .disable_x_axis()
                .y_desc(&self.value_label)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .y_label_formatter(&|v| label(*v))
                .draw()
                .map_err(failed)?;
            let steps = 128;
            let step = (value_high - value_low) / steps as f64;
            scale
                .draw_series((0..steps).map(|n| {
                    let low = value_low + n as f64 * step;
                    let colour = rgb(viridis((n as f64 + 0.5) / steps as f64));
                    Rectangle::new([(0.0, low), (1.0, low + step)], colour.filled())
                }))
                .map_err(failed)?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decoded_size(bytes: &[u8]) -> (u32, u32) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().unwrap();
        (reader.info().width, reader.info().height)
    }

    /// The pixels of a PNG made by [`encode_png`] (RGB, 8 bits).
    fn pixels(bytes: &[u8]) -> Vec<u8> {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buffer).unwrap();
        buffer
    }

    /// A ratio chart draws a PNG of the figure size whatever its ratios, wrong signs and
    /// non-finite values included, and its axis spans the ratios it holds.
    #[test]
    fn a_ratio_chart_spans_its_ratios_and_draws() {
        let chart = RatioChart {
            title: "model / measured".into(),
            rows: vec!["b8 net".into(), "i1 erosion".into(), "d12 net".into()],
            series: vec![
                Series {
                    label: "sheetflow".into(),
                    points: vec![(0.0, 1.1), (1.0, 12.0), (2.0, -0.5)],
                },
                Series {
                    label: "1DV".into(),
                    points: vec![(0.0, 1.2), (2.0, 0.47), (1.0, f64::NAN)],
                },
            ],
            guides: vec![0.7, 1.0, 1.3],
        };
        let (low, high) = chart.ratio_range();
        assert!(
            (low - 0.2).abs() < 1e-12 && (high - 18.0).abs() < 1e-9,
            "{low} {high}"
        );
        assert_eq!(decoded_size(&chart.render().unwrap()), (WIDTH, HEIGHT));
    }

    #[test]
    fn the_embedded_font_parses_and_draws_text() {
        assert!(font_ready());
        let with_text = render_with(|root| {
            root.draw_text(
                "theta = 0.44",
                &(FAMILY, 40).into_text_style(root),
                (20, 20),
            )
            .map_err(|error| error.to_string())
        })
        .unwrap();
        let blank = render_with(|_| Ok(())).unwrap();
        let dark = |bytes: &[u8]| pixels(bytes).iter().filter(|&&v| v < 128).count();
        assert_eq!(dark(&blank), 0);
        // Ten glyphs 40 px high ink a few thousand pixel channels.
        assert!(dark(&with_text) > 1000, "{} dark", dark(&with_text));
    }

    #[test]
    fn a_line_plot_encodes_as_a_png_of_its_size() {
        for log_x in [false, true] {
            let plot = LinePlot {
                title: "test".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![Series {
                    label: "sin".into(),
                    points: (1..100)
                        .map(|i| (i as f64, (i as f64 / 10.0).sin()))
                        .collect(),
                }],
                log_x,
                dots: false,
                measured: vec![Series {
                    label: "measured".into(),
                    points: vec![(5.0, 0.4), (50.0, -0.9)],
                }],
            };
            assert_eq!(decoded_size(&plot.render().unwrap()), (WIDTH, HEIGHT));
        }
    }

    #[test]
    fn the_grain_view_draws_its_colour_bar_from_the_lowest_to_the_highest_value() {
        let scatter = ColouredScatter {
            title: "grains".into(),
            x_label: "x (m)".into(),
            y_label: "z (m)".into(),
            value_label: "u (m/s)".into(),
            points: (0..200)
                .map(|i| (i as f64 * 1e-4, (i % 10) as f64 * 1e-4, i as f64 / 200.0))
                .collect(),
        };
        let bytes = scatter.render().unwrap();
        assert_eq!(decoded_size(&bytes), (WIDTH, HEIGHT));
        let image = pixels(&bytes);
        let has = |colour: Colour| image.chunks(3).any(|p| p == colour);
        assert!(has(viridis(0.5 / 128.0)), "the bar's lowest colour");
        assert!(has(viridis(127.5 / 128.0)), "the bar's highest colour");
    }

    #[test]
    fn viridis_runs_from_purple_to_yellow() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(-1.0), viridis(0.0));
        assert_eq!(viridis(0.5), [33, 145, 140]);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(label(0.0), "0");
        assert_eq!(label(0.25), "0.25");
        assert_eq!(label(1.5e-4), "1.5e-4");
        assert_eq!(label(12.0), "12");
    }
}
