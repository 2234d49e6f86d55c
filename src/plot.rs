//! PNG charts for figures and reports: line charts (radiance against ρ, the seed's Figure 4) and scatter
//! charts (accuracy against time), on linear or logarithmic axes.
//!
//! Drawn with plotters into an RGB buffer that the `image` crate encodes, so no second PNG encoder is built.
//! Text uses DejaVu Sans, bundled in `assets/fonts` (Bitstream Vera licence, beside it) and registered from
//! bytes: charts have labels on machines without any system font. Points that cannot be drawn (non-finite,
//! or ≤ 0 on a logarithmic axis) are skipped; a line series is broken there rather than joined across.

use crate::error::{Error, Result};
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans 2.37, the one font of every chart.
const FONT_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The family name the bundled font is registered under.
const FONT_FAMILY: &str = "sans-serif";

/// Series colours, in order: Okabe & Ito's palette (distinct for the common colour-vision deficiencies),
/// without its yellow, which is too pale on white.
pub const PALETTE: [(u8, u8, u8); 7] =
    [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (86, 180, 233), (230, 159, 0), (0, 0, 0)];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Stroke {
    /// A solid line through the points in order.
    #[default]
    Line,
    /// A dashed line through the points in order (a model beside measured dots, say).
    Dashed,
    /// A filled marker at each point, no line (scatter plots).
    Dots,
    /// A dashed line through the points with an open ring round each (a Pareto front: its points stay
    /// marked when it has only one, or when its segments hide behind the dots they join).
    DashedRings,
}

/// One named set of (x, y) points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend label; empty to leave the series out of the legend.
    pub name: String,
    /// The points, in drawing order for lines.
    pub points: Vec<(f64, f64)>,
    /// Line, dashed line or markers.
    pub stroke: Stroke,
    /// Index into [`PALETTE`] (taken modulo its length); `None`: the series' position in the slice. Give a
    /// measurement and its model the same index to pair them.
    pub colour: Option<usize>,
}

/// How an axis maps values to positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scale {
    /// Equal steps for equal differences.
    #[default]
    Linear,
    /// Equal steps for equal ratios (base 10); values ≤ 0 cannot be drawn.
    Log,
}

/// One axis: label, scale and range.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Axis {
    /// Label, with units.
    pub label: String,
    /// Linear or logarithmic.
    pub scale: Scale,
    /// Fixed (low, high) range; `None`: the drawable points' range, padded by 3 % on a linear axis and out to
    /// whole decades on a log one.
    pub range: Option<(f64, f64)>,
}

/// Where the legend sits inside the plot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LegendPosition {
    /// Top left.
    UpperLeft,
    /// Top right.
    #[default]
    UpperRight,
    /// Halfway down the left side.
    MiddleLeft,
    /// Halfway down the right side.
    MiddleRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
    /// Right of the plotting area, beside its top: it covers no data whatever the points (the plot narrows
    /// by the legend's width).
    OutsideRight,
    /// Top-left corner at this point of the data (for the empty part of a busy plot).
    At {
        /// Horizontal position, x axis units.
        x: f64,
        /// Vertical position, y axis units.
        y: f64,
    },
}

/// Everything about a chart except its data.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Small text under the plot (what the dashes mean, which model), one line per `\n`; empty for none.
    pub caption: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// Where the legend goes (drawn only when some series has a name).
    pub legend: LegendPosition,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
}

impl Default for Chart {
    fn default() -> Self {
        Self {
            title: String::new(),
            caption: String::new(),
            x: Axis::default(),
            y: Axis::default(),
            legend: LegendPosition::default(),
            width_px: 1000,
            height_px: 650,
        }
    }
}

/// Writes `series` as one chart to the PNG file `path` (see [`encode_png`]), atomically.
pub fn write_png(path: &Path, chart: &Chart, series: &[Series]) -> Result<()> {
    let png = encode_png(chart, series).map_err(|e| match e {
        Error::ImageWrite { reason, .. } => Error::ImageWrite { path: path.to_path_buf(), reason },
        other => other,
    })?;
    crate::io::write_file_atomically(path, &png)
}

/// Draws `series` as one chart and encodes it as a PNG file in memory, each series drawn by its [`Stroke`]:
/// line charts, scatter charts (all [`Stroke::Dots`], say on a log x axis for accuracy against time) and
/// mixtures. Writing is the caller's (the command line's all-or-nothing writer, or [`write_png`]).
pub fn encode_png(chart: &Chart, series: &[Series]) -> Result<Vec<u8>> {
    let fail = |reason: String| Error::ImageWrite { path: std::path::PathBuf::from("<in-memory png>"), reason };
    if chart.width_px < 64 || chart.height_px < 64 {
        return Err(Error::invalid(
            "chart size",
            format!("{}x{}", chart.width_px, chart.height_px),
            "must be at least 64x64 px",
        ));
    }
    register_font().map_err(|e| fail(e.to_string()))?;
    let (w, h) = (chart.width_px, chart.height_px);
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let x = axis_range(&chart.x, series.iter().flat_map(|s| drawable_points(s, chart).map(|p| p.0)));
        let y = axis_range(&chart.y, series.iter().flat_map(|s| drawable_points(s, chart).map(|p| p.1)));
        // The plotting area's size, near enough to space the log axes' labels (label areas, margins, title).
        let (x_px, y_px) = (f64::from(w) - 132.0, f64::from(h) - 130.0);
        let log_x = || {
            let (labelled, grid) = log_ticks(&x, x_px, 64.0);
            x.clone().log_scale().with_key_points(labelled).with_light_points(grid)
        };
        let log_y = || {
            let (labelled, grid) = log_ticks(&y, y_px, 26.0);
            y.clone().log_scale().with_key_points(labelled).with_light_points(grid)
        };
        let drawn = match (chart.x.scale, chart.y.scale) {
            (Scale::Linear, Scale::Linear) => draw(&root, chart, series, x.clone(), y.clone()),
            (Scale::Linear, Scale::Log) => draw(&root, chart, series, x.clone(), log_y()),
            (Scale::Log, Scale::Linear) => draw(&root, chart, series, log_x(), y.clone()),
            (Scale::Log, Scale::Log) => draw(&root, chart, series, log_x(), log_y()),
        };
        drawn.map_err(|e| fail(format!("drawing the chart: {e}")))?;
        root.present().map_err(|e| fail(format!("drawing the chart: {e}")))?;
    }
    let mut png = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut png),
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| fail(e.to_string()))?;
    Ok(png)
}

/// Registers the bundled font once per process.
fn register_font() -> std::result::Result<(), &'static str> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font does not parse")
    }
}

/// The points of `series` that the chart's axes can show.
fn drawable_points<'a>(series: &'a Series, chart: &Chart) -> impl Iterator<Item = (f64, f64)> + 'a {
    let (x_log, y_log) = (chart.x.scale == Scale::Log, chart.y.scale == Scale::Log);
    series.points.iter().copied().filter(move |&(x, y)| drawable(x, x_log) && drawable(y, y_log))
}

/// Whether a value has a position on an axis.
fn drawable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// The axis' fixed range, or the padded range of `values` that it can show.
fn axis_range(axis: &Axis, values: impl Iterator<Item = f64>) -> Range<f64> {
    if let Some((lo, hi)) = axis.range {
        return lo..hi;
    }
    let log = axis.scale == Scale::Log;
    let (lo, hi) = values
        .filter(|&v| drawable(v, log))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !(lo <= hi) {
        return if log { 0.1..10.0 } else { 0.0..1.0 };
    }
    if log {
        // 4 % of the span in log space each side (at least a factor 1.25 overall), so the points fill the chart;
        // `log_tick_label` keeps enough labelled ticks inside any such range.
        let (a, b) = (lo.log10(), hi.log10());
        let pad = (0.04 * (b - a)).max(0.05);
        let mut range = 10f64.powf(a - pad)..10f64.powf(b + pad);
        // At least two whole steps (1..9 × 10^e) inside, so at least two ticks are labelled: widen to the
        // step below, then to the one above.
        if log_steps(&range, &STEPS, 1).len() < 2 {
            let e = 10f64.powf(range.start.log10().floor());
            range.start = (range.start / e).floor() * e;
        }
        if log_steps(&range, &STEPS, 1).len() < 2 {
            let e = 10f64.powf(range.end.log10().floor());
            range.end = (range.end / e).ceil() * e;
        }
        return range;
    }
    let pad = if hi > lo { 0.03 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    (lo - pad)..(hi + pad)
}

/// Tick labels without float noise: plain decimals for moderate values, powers of ten otherwise.
fn tick_label(v: &f64) -> String {
    let v = *v;
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&v.abs()) {
        // Mantissa to 3 decimals, trailing zeros dropped: 1e-4, 2.5e-5.
        let text = format!("{v:.3e}");
        let (mantissa, exponent) = text.split_once('e').expect("{:e} always has an exponent");
        let mantissa =
            if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.') } else { mantissa };
        return format!("{mantissa}e{exponent}");
    }
    let text = format!("{v:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The whole steps of a log axis' decade.
const STEPS: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];

/// A log axis' ticks over `range`: the labelled ones, the densest of the powers of ten, the 1-2-5 steps or every
/// step that leaves `label_px` between neighbours on an axis of `axis_px`, and the unlabelled grid lines (every
/// step). Plotters' own log ticks start at the first power of ten inside the range, so a range within a decade
/// got no label at all, and they repeat each power of ten (drawn twice, in bold).
fn log_ticks(range: &Range<f64>, axis_px: f64, label_px: f64) -> (Vec<f64>, Vec<f64>) {
    const SETS: [(&[f64], f64); 3] = [(&STEPS, 0.0458), (&[1.0, 2.0, 5.0], 0.301), (&[1.0], 1.0)];
    let decades = (range.end / range.start).log10().max(1e-9);
    let px_per_decade = axis_px / decades;
    let steps = |set: &[f64], every: usize| log_steps(range, set, every);
    let every = (label_px / px_per_decade).ceil().max(1.0) as usize;
    let labelled = SETS
        .iter()
        .find(|(_, gap)| gap * px_per_decade >= label_px)
        .map(|(set, _)| steps(set, 1))
        .filter(|ticks| ticks.len() >= 2)
        .unwrap_or_else(|| if every > 1 { steps(&[1.0], every) } else { steps(&STEPS, 1) });
    (labelled, steps(&STEPS, 1))
}

/// The values `m·10^e` in `range` for `m` in `set`, of every `every`-th decade.
fn log_steps(range: &Range<f64>, set: &[f64], every: usize) -> Vec<f64> {
    let (first, last) = (range.start.log10().floor() as i32, range.end.log10().ceil() as i32);
    let decades = (first..=last).filter(|e| ((e - first) as usize).is_multiple_of(every));
    let all = decades.flat_map(|e| set.iter().map(move |m| m * 10f64.powi(e)));
    // A step within 1e-9 of the range still counts, so rounding cannot drop an end decade's label.
    all.filter(|v| *v >= range.start * (1.0 - 1e-9) && *v <= range.end * (1.0 + 1e-9)).collect()
}

/// A series' legend marker with its left end at `(lx, ly)`, pixels.
fn legend_marker<DB: DrawingBackend>(
    stroke: Stroke,
    colour: RGBColor,
    style: ShapeStyle,
    (lx, ly): (i32, i32),
) -> DynElement<'static, DB, (i32, i32)> {
    match stroke {
        Stroke::Line => PathElement::new(vec![(lx, ly), (lx + 28, ly)], style).into_dyn(),
        Stroke::Dashed => DashedPathElement::new(vec![(lx, ly), (lx + 28, ly)], 7, 4, style).into_dyn(),
        Stroke::Dots => Circle::new((lx + 14, ly), 4, colour.filled()).into_dyn(),
        Stroke::DashedRings => Circle::new((lx + 14, ly), 6, style).into_dyn(),
    }
}

/// Pixels between the plotting area and a legend outside it.
const LEGEND_GAP_PX: i32 = 24;

/// The width a legend right of the plot needs (its longest label in `label_font`, the marker and margins),
/// 0 for a legend inside it or none.
fn outside_legend_px(chart: &Chart, series: &[Series], label_font: &FontDesc<'_>) -> u32 {
    if chart.legend != LegendPosition::OutsideRight {
        return 0;
    }
    let widest = series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| label_font.box_size(&s.name).map_or(10 * s.name.chars().count() as u32, |(w, _)| w))
        .max();
    // Plotters' legend: a 30-px marker area and 10-px margins around the labels.
    widest.map_or(0, |w| w + 60 + LEGEND_GAP_PX.unsigned_abs())
}

/// The chart itself, generic over the two axes' coordinate kinds.
fn draw<DB, X, Y>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &Chart,
    series: &[Series],
    x: X,
    y: Y,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    root.fill(&WHITE)?;
    let font = |size: u32| (FONT_FAMILY, size).into_font();
    let body = if chart.caption.is_empty() {
        root.clone()
    } else {
        const LINE_PX: u32 = 22;
        let lines: Vec<&str> = chart.caption.lines().collect();
        let foot_px = (10 + LINE_PX * lines.len() as u32).min(root.dim_in_pixel().1 / 2);
        let (body, foot) = root.split_vertically(root.dim_in_pixel().1 - foot_px);
        for (k, line) in lines.into_iter().enumerate() {
            let y = 2 + (LINE_PX * k as u32) as i32;
            foot.draw(&Text::new(line.to_string(), (24, y), font(17).color(&BLACK.mix(0.8))))?;
        }
        body
    };
    let legend_px = outside_legend_px(chart, series, &font(17));
    let mut ctx = ChartBuilder::on(&body)
        .caption(&chart.title, font(26))
        .margin(14)
        // Room for half of the last x tick's label, centred on the right edge ("10000" was cut to "1000"), and
        // for a legend outside.
        .margin_right(40 + legend_px)
        .x_label_area_size(52)
        .y_label_area_size(78)
        .build_cartesian_2d(x, y)?;
    ctx.configure_mesh()
        .x_desc(chart.x.label.as_str())
        .y_desc(chart.y.label.as_str())
        .axis_desc_style(font(20))
        .label_style(font(17))
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    let mut any_named = false;
    let mut outside = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let (r, g, b) = PALETTE[s.colour.unwrap_or(k) % PALETTE.len()];
        let colour = RGBColor(r, g, b);
        let dashed = matches!(s.stroke, Stroke::Dashed | Stroke::DashedRings);
        let style = colour.stroke_width(if dashed { 2 } else { 3 });
        let stroke = s.stroke;
        let mut annotation = None;
        if stroke == Stroke::Dots {
            annotation = Some(ctx.draw_series(drawable_points(s, chart).map(|p| Circle::new(p, 3, colour.filled())))?);
        } else {
            // Consecutive drawable points form one polyline; an undrawable point ends it.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &(px, py) in &s.points {
                if drawable(px, chart.x.scale == Scale::Log) && drawable(py, chart.y.scale == Scale::Log) {
                    runs.last_mut().expect("never empty").push((px, py));
                } else if !runs.last().expect("never empty").is_empty() {
                    runs.push(Vec::new());
                }
            }
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                annotation = Some(if dashed {
                    ctx.draw_series(DashedLineSeries::new(run, 9, 6, style))?
                } else {
                    ctx.draw_series(LineSeries::new(run, style))?
                });
            }
            if stroke == Stroke::DashedRings {
                annotation = Some(ctx.draw_series(drawable_points(s, chart).map(|p| Circle::new(p, 7, style)))?);
            }
        }
        if let (Some(annotation), false) = (annotation, s.name.is_empty()) {
            any_named = true;
            outside.push((s.name.clone(), stroke, colour, style));
            annotation.label(s.name.clone()).legend(move |at| legend_marker(stroke, colour, style, at));
        }
    }
    if any_named && chart.legend == LegendPosition::OutsideRight {
        // Plotters keeps its own legend inside the plotting area: this one is drawn beside it, on the body.
        let (xs, ys) = ctx.plotting_area().get_pixel_range();
        let (x0, y0) = (xs.end + LEGEND_GAP_PX, ys.start);
        let x1 = x0 + i32::try_from(legend_px).unwrap_or(0) - LEGEND_GAP_PX - 10;
        let rows = i32::try_from(outside.len()).unwrap_or(0);
        body.draw(&Rectangle::new([(x0, y0), (x1, y0 + 22 * rows + 10)], BLACK.mix(0.4)))?;
        for (k, (name, stroke, colour, style)) in outside.into_iter().enumerate() {
            let y = y0 + 16 + 22 * i32::try_from(k).unwrap_or(0);
            body.draw(&legend_marker(stroke, colour, style, (x0 + 8, y)))?;
            body.draw(&Text::new(name, (x0 + 44, y - 9), font(17)))?;
        }
    } else if any_named {
        let position = match chart.legend {
            LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPosition::MiddleLeft => SeriesLabelPosition::MiddleLeft,
            LegendPosition::MiddleRight => SeriesLabelPosition::MiddleRight,
            LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
            LegendPosition::OutsideRight => SeriesLabelPosition::UpperRight, // drawn above instead
            LegendPosition::At { x, y } => {
                // Legend coordinates are pixels relative to the plotting area.
                let (px, py) = ctx.backend_coord(&(x, y));
                let (ox, oy) = ctx.plotting_area().get_base_pixel();
                SeriesLabelPosition::Coordinate(px - ox, py - oy)
            }
        };
        ctx.configure_series_labels()
            .label_font(font(17))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .position(position)
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(scale: Scale) -> Chart {
        Chart {
            title: "test".into(),
            caption: "dashed: model\nsecond line".into(),
            x: Axis { label: "x".into(), ..Axis::default() },
            y: Axis { label: "y".into(), scale, range: None },
            legend: LegendPosition::At { x: 10.0, y: 20.0 },
            width_px: 320,
            height_px: 200,
        }
    }

    #[test]
    fn writes_a_decodable_png_of_the_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let line = Series {
            name: "line".into(),
            points: (0..50).map(|k| (k as f64, 1.0 + k as f64)).collect(),
            ..Default::default()
        };
        let series = [
            line.clone(),
            Series {
                name: "dashed".into(),
                points: vec![(0.0, 2.0), (49.0, 40.0)],
                stroke: Stroke::Dashed,
                colour: Some(0),
            },
            Series { name: "dots".into(), stroke: Stroke::Dots, ..line },
        ];
        for (x_scale, y_scale) in
            [(Scale::Linear, Scale::Linear), (Scale::Linear, Scale::Log), (Scale::Log, Scale::Log)]
        {
            let path = dir.path().join(format!("{x_scale:?}-{y_scale:?}.png"));
            let mut c = chart(y_scale);
            c.x.scale = x_scale;
            write_png(&path, &c, &series).unwrap();
            let png = image::open(&path).unwrap();
            assert_eq!((png.width(), png.height()), (320, 200), "{x_scale:?} x, {y_scale:?} y");
            let rgb = png.to_rgb8();
            assert!(rgb.pixels().any(|p| p.0 == [0, 114, 178]), "the first series' colour is drawn");
        }
    }

    #[test]
    fn a_legend_outside_covers_no_data() {
        // Dots in all four corners of fixed axes: a legend inside the plot, in any corner, covers one (as the
        // upper right one covered the stereo plot's triangulation points) and blends it with its white
        // background. Outside, all four dots keep their colour: four times one dot's pixels.
        let corners = [(1.5, 1.5), (1.5, 80.0), (80.0, 1.5), (80.0, 80.0)];
        let blue = |legend: LegendPosition, points: &[(f64, f64)]| {
            let axis = |label: &str| Axis { label: label.into(), scale: Scale::Log, range: Some((1.0, 100.0)) };
            let c = Chart { legend, x: axis("x"), y: axis("y"), width_px: 500, height_px: 300, ..chart(Scale::Log) };
            let dots =
                Series { name: "corners".into(), points: points.to_vec(), stroke: Stroke::Dots, colour: Some(0) };
            let png = image::load_from_memory(&encode_png(&c, &[dots]).unwrap()).unwrap().to_rgb8();
            png.pixels().filter(|p| p.0 == [0, 114, 178]).count()
        };
        let dots = |legend| blue(legend, &corners) - blue(legend, &[]);
        let one = blue(LegendPosition::OutsideRight, &corners[..1]) - blue(LegendPosition::OutsideRight, &[]);
        assert!(one > 0, "a dot is drawn");
        assert_eq!(dots(LegendPosition::OutsideRight), 4 * one, "outside: every dot whole");
        for inside in [LegendPosition::UpperRight, LegendPosition::LowerLeft] {
            assert!(dots(inside) < 4 * one, "{inside:?}: a corner dot is covered");
        }
    }

    #[test]
    fn undrawable_points_are_skipped_without_panicking() {
        let dir = tempfile::tempdir().unwrap();
        let points = vec![(0.0, 1.0), (1.0, f64::NAN), (f64::INFINITY, 2.0), (2.0, 0.0), (3.0, -1.0), (4.0, 3.0)];
        let nothing = vec![(f64::NAN, f64::NAN)];
        let path = dir.path().join("odd.png");
        for scale in [Scale::Linear, Scale::Log] {
            for pts in [&points, &nothing, &Vec::new()] {
                for stroke in [Stroke::Line, Stroke::Dashed, Stroke::Dots, Stroke::DashedRings] {
                    let series = [Series { name: "odd".into(), points: pts.clone(), stroke, colour: None }];
                    write_png(&path, &chart(scale), &series).unwrap();
                    assert_eq!(image::image_dimensions(&path).unwrap(), (320, 200));
                }
            }
        }
    }

    #[test]
    fn an_unwritable_path_is_an_image_write_error_naming_it() {
        let path = Path::new("/nonexistent-dir/chart.png");
        let err = write_png(path, &chart(Scale::Linear), &[]).unwrap_err();
        assert!(matches!(err, Error::ImageWrite { .. }), "{err:?}");
        assert!(err.to_string().contains("/nonexistent-dir/chart.png"), "{err}");
    }

    #[test]
    fn log_ticks_are_labelled_sparsely_enough_not_to_overlap() {
        // The stereo Pareto plot's y axis, within one decade on 400 px: every step, none outside the range.
        let (labelled, grid) = log_ticks(&(0.0038..0.0095), 400.0, 26.0);
        assert_eq!(
            labelled.iter().map(tick_label).collect::<Vec<_>>(),
            ["0.004", "0.005", "0.006", "0.007", "0.008", "0.009"]
        );
        assert_eq!(grid.len(), 6);
        // Its x axis, 13000 to 120000 on 870 px: 1-2-5, each power of ten once.
        let (labelled, _) = log_ticks(&(13000.0..120000.0), 870.0, 64.0);
        assert_eq!(labelled, [20000.0, 50000.0, 100000.0]);
        // Twelve decades on 200 px: every other power of ten.
        let (labelled, _) = log_ticks(&(1e-6..1e6), 200.0, 26.0);
        assert_eq!(labelled.len(), 7, "{labelled:?}");
        assert!(labelled.windows(2).all(|p| (p[1] / p[0] - 100.0).abs() < 1e-9));
    }

    #[test]
    fn a_log_range_narrower_than_two_steps_is_widened_to_two() {
        let axis = Axis { label: String::new(), scale: Scale::Log, range: None };
        // Depth errors from 0.0121 to 0.0185: only 0.02 inside the padded range.
        let range = axis_range(&axis, [0.0121, 0.0185].into_iter());
        assert!(range.start <= 0.0121 && range.end >= 0.0185, "{range:?}");
        assert!(log_steps(&range, &STEPS, 1).len() >= 2, "{range:?}");
        assert!((range.start - 0.01).abs() < 1e-12, "widened to the step below: {range:?}");
    }

    #[test]
    fn the_last_x_label_is_not_cut_at_the_right_edge() {
        let mut c = chart(Scale::Log);
        c.x = Axis { label: "x".into(), scale: Scale::Log, range: Some((100.0, 10000.0)) };
        let series = [Series { name: String::new(), points: vec![(200.0, 1.0), (5000.0, 10.0)], ..Default::default() }];
        let png = image::load_from_memory(&encode_png(&c, &series).unwrap()).unwrap().to_rgb8();
        let ink = (png.width() - 4..png.width())
            .flat_map(|x| (0..png.height()).map(move |y| (x, y)))
            .filter(|&(x, y)| png.get_pixel(x, y).0.iter().any(|&c| c < 200))
            .count();
        assert_eq!(ink, 0, "dark pixels in the last 4 columns: a label runs off the chart");
    }

    #[test]
    fn a_front_of_one_point_is_still_drawn_as_a_ring() {
        // A dashed line through one point draws nothing; the ring marks it (the stereo Pareto plot's case).
        let (r, g, b) = PALETTE[1];
        let ink = |stroke| {
            let series = [Series { name: String::new(), points: vec![(3.0, 5.0)], stroke, colour: Some(1) }];
            let png = image::load_from_memory(&encode_png(&chart(Scale::Linear), &series).unwrap()).unwrap();
            png.to_rgb8().pixels().filter(|p| p.0 == [r, g, b]).count()
        };
        assert_eq!(ink(Stroke::Dashed), 0, "a one-point dashed line has no ink");
        assert!(ink(Stroke::DashedRings) > 20, "the ring of a one-point front is drawn");
    }

    #[test]
    fn tick_labels_have_no_float_noise() {
        assert_eq!(tick_label(&0.30000000000000004), "0.3");
        assert_eq!(tick_label(&1e-4), "1e-4");
        assert_eq!(tick_label(&9.000000001e-4), "9e-4");
        assert_eq!(tick_label(&-2.5e6), "-2.5e6");
        assert_eq!(tick_label(&100.0), "100");
        assert_eq!(tick_label(&0.0), "0");
    }
}
