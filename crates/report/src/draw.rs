//! The checks each chart kind makes before anything is written, and its drawing on any plotters
//! backend (the same code draws the PNG and the SVG).

use crate::{Axes, BoxStats, ChartError, Figure, Group, Matrix, Series};
use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

type Area<DB> = DrawingArea<DB, Shift>;

const FONT: &str = "sans-serif";
const TITLE: u32 = 28;
const CAPTION: u32 = 22;
const AXIS: u32 = 19;
const TICK: u32 = 16;
const LEGEND: u32 = 17;
const VALUE: u32 = 15;
/// A rough width of one character of the tick and legend text, for sizing label areas.
const CHAR_PX: u32 = 10;
/// Side of one heatmap cell in pixels.
const CELL: u32 = 100;

/// Tableau 10: colours told apart at a glance.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

// ---- checks -------------------------------------------------------------------------------

fn finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<(), ChartError> {
    if values.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        Err(ChartError::Invalid(format!(
            "{what}: a value is not a finite number"
        )))
    }
}

fn check_range(chart: &str, range: Option<(f64, f64)>) -> Result<(), ChartError> {
    match range {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(
            ChartError::Invalid(format!("{chart}: range {lo}..{hi} is empty or not finite")),
        ),
        _ => Ok(()),
    }
}

pub fn check_lines(panels: &[(Axes, Vec<Series>)]) -> Result<(), ChartError> {
    if panels.is_empty() {
        return Err(ChartError::Empty("line chart row: no panels".into()));
    }
    for (axes, series) in panels {
        let chart = format!("line chart {:?}", axes.title);
        if series.is_empty() {
            return Err(ChartError::Empty(format!("{chart}: no series")));
        }
        if series.iter().all(|s| s.points.is_empty()) {
            return Err(ChartError::Empty(format!("{chart}: no series has a point")));
        }
        for s in series {
            finite(
                &format!("{chart}: series {:?}", s.name),
                s.points.iter().flat_map(|&(x, y)| [x, y]),
            )?;
        }
        check_range(&chart, axes.y_range)?;
    }
    Ok(())
}

pub fn check_bars(axes: &Axes, categories: &[String], bars: &[Group]) -> Result<(), ChartError> {
    let chart = format!("bar chart {:?}", axes.title);
    if categories.is_empty() {
        return Err(ChartError::Empty(format!("{chart}: no categories")));
    }
    if bars.is_empty() {
        return Err(ChartError::Empty(format!("{chart}: no bars")));
    }
    for g in bars {
        if g.values.len() != categories.len() {
            return Err(ChartError::Invalid(format!(
                "{chart}: bars {:?} have {} values for {} categories",
                g.name,
                g.values.len(),
                categories.len()
            )));
        }
        finite(
            &format!("{chart}: bars {:?}", g.name),
            g.values.iter().copied(),
        )?;
    }
    check_range(&chart, axes.y_range)
}

pub fn check_boxes(axes: &Axes, groups: &[Group]) -> Result<Vec<BoxStats>, ChartError> {
    let chart = format!("box plot {:?}", axes.title);
    if groups.is_empty() {
        return Err(ChartError::Empty(format!("{chart}: no groups")));
    }
    check_range(&chart, axes.y_range)?;
    groups
        .iter()
        .map(|g| {
            let what = format!("{chart}: group {:?}", g.name);
            if g.values.is_empty() {
                return Err(ChartError::Empty(format!("{what} has no values")));
            }
            finite(&what, g.values.iter().copied())?;
            Ok(BoxStats::of(&g.values).expect("finite and not empty"))
        })
        .collect()
}

pub fn check_matrices(title: &str, panels: &[Matrix]) -> Result<(), ChartError> {
    if panels.is_empty() {
        return Err(ChartError::Empty(format!(
            "heatmap row {title:?}: no panels"
        )));
    }
    for m in panels {
        let chart = format!("heatmap {:?}", m.title);
        if m.rows.is_empty() || m.cols.is_empty() {
            return Err(ChartError::Empty(format!("{chart}: no cells")));
        }
        if m.values.len() != m.rows.len() {
            return Err(ChartError::Invalid(format!(
                "{chart}: {} rows of values for {} row labels",
                m.values.len(),
                m.rows.len()
            )));
        }
        for (i, row) in m.values.iter().enumerate() {
            if row.len() != m.cols.len() {
                return Err(ChartError::Invalid(format!(
                    "{chart}: row {} has {} values for {} columns",
                    i + 1,
                    row.len(),
                    m.cols.len()
                )));
            }
        }
        finite(&chart, m.values.iter().flatten().copied())?;
        check_range(&chart, m.range)?;
    }
    Ok(())
}

// ---- shared pieces ------------------------------------------------------------------------

/// The smallest and largest of some values (all finite, at least one).
fn span(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// A span widened by `pad` of its length on each side, and to a unit around a single value.
fn widen((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    if hi > lo {
        let d = (hi - lo) * pad;
        (lo - d, hi + d)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

/// A category axis: `names[i]` at `i`, with one labelled tick per category and no grid.
struct Categories {
    names: Vec<String>,
}

impl Categories {
    fn new(names: impl IntoIterator<Item = impl Into<String>>) -> Categories {
        Categories {
            names: names.into_iter().map(Into::into).collect(),
        }
    }
}

impl Ranged for Categories {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, (from, to): (i32, i32)) -> i32 {
        let t = (value + 0.5) / self.names.len() as f64;
        from + ((to - from) as f64 * t).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            (0..self.names.len()).map(|i| i as f64).collect()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.names.len() as f64 - 0.5
    }
}

impl ValueFormatter<f64> for Categories {
    fn format_ext(&self, value: &f64) -> String {
        let i = value.round();
        if i >= 0.0 && (i as usize) < self.names.len() {
            self.names[i as usize].clone()
        } else {
            String::new()
        }
    }
}

/// A tick value without trailing zeros: `1`, `0.5`, `2.25`.
fn tick(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A chart with one slot per category along x and values along y, captioned and meshed the same
/// way for bar charts and box plots.
fn categorical_chart<'a, DB: DrawingBackend>(
    plot: &'a Area<DB>,
    axes: &Axes,
    categories: Categories,
    y: std::ops::Range<f64>,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<Categories, plotters::coord::types::RangedCoordf64>>,
    String,
> {
    let mut chart = ChartBuilder::on(plot)
        .caption(&axes.title, (FONT, CAPTION))
        .margin(14)
        .x_label_area_size(56)
        .y_label_area_size(76)
        .build_cartesian_2d(categories, y)
        .map_err(msg)?;
    axes_mesh(&mut chart, axes)
        .disable_x_mesh()
        .y_label_formatter(&tick)
        .draw()
        .map_err(msg)?;
    Ok(chart)
}

/// The mesh of a chart with axes: their titles, the fonts and light grey grid lines.
fn axes_mesh<'a, 'b, DB, X, Y>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    axes: &Axes,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        .axis_desc_style((FONT, AXIS))
        .label_style((FONT, TICK))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240));
    mesh
}

fn longest(names: impl IntoIterator<Item = impl AsRef<str>>) -> u32 {
    names
        .into_iter()
        .map(|n| n.as_ref().chars().count() as u32)
        .max()
        .unwrap_or(0)
}

enum Mark {
    Line(RGBColor),
    Swatch(RGBColor),
    Median,
    Mean,
}

fn legend_width(labels: impl IntoIterator<Item = impl AsRef<str>>) -> u32 {
    70 + longest(labels) * CHAR_PX
}

/// A legend in a strip of its own beside the plot, so it never hides data.
fn draw_legend<DB: DrawingBackend>(
    area: &Area<DB>,
    entries: &[(&str, Mark)],
) -> Result<(), String> {
    let font = TextStyle::from((FONT, LEGEND).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (label, mark)) in entries.iter().enumerate() {
        let y = 64 + i as i32 * 30;
        match mark {
            Mark::Line(c) => area.draw(&PathElement::new(vec![(8, y), (42, y)], c.stroke_width(3))),
            Mark::Swatch(c) => area.draw(&Rectangle::new([(14, y - 9), (36, y + 9)], c.filled())),
            Mark::Median => area.draw(&PathElement::new(
                vec![(10, y), (40, y)],
                BLACK.stroke_width(3),
            )),
            Mark::Mean => area.draw(&Cross::new((25, y), 6, BLACK.stroke_width(2))),
        }
        .map_err(msg)?;
        area.draw(&Text::new(label.to_string(), (50, y), font.clone()))
            .map_err(msg)?;
    }
    Ok(())
}

/// (rows, columns) of the grid `n` panels are laid out in: one row of up to three, then rows
/// of at most three columns, as even as can be (4 panels: 2 × 2).
pub fn grid(n: usize) -> (usize, usize) {
    let rows = n.div_ceil(3);
    (rows, n.div_ceil(rows))
}

/// The whole area under `title` (none when empty), on a white background.
fn titled<DB: DrawingBackend>(root: &Area<DB>, title: &str) -> Result<Area<DB>, String> {
    root.fill(&WHITE).map_err(msg)?;
    if title.is_empty() {
        Ok(root.clone())
    } else {
        root.titled(title, (FONT, TITLE)).map_err(msg)
    }
}

// ---- line charts --------------------------------------------------------------------------

pub struct Lines<'a> {
    title: &'a str,
    panels: &'a [(Axes, Vec<Series>)],
    /// Every series name once, in first-seen order: its index picks its colour.
    names: Vec<&'a str>,
}

impl<'a> Lines<'a> {
    pub fn new(title: &'a str, panels: &'a [(Axes, Vec<Series>)]) -> Lines<'a> {
        let mut names: Vec<&str> = Vec::new();
        for s in panels.iter().flat_map(|(_, series)| series) {
            if !names.contains(&s.name.as_str()) {
                names.push(&s.name);
            }
        }
        Lines {
            title,
            panels,
            names,
        }
    }
}

impl Figure for Lines<'_> {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = grid(self.panels.len());
        let (w, h) = if self.panels.len() == 1 {
            (1000, 600)
        } else {
            (640 * cols as u32, 520 * rows as u32)
        };
        let title = if self.title.is_empty() { 0 } else { 50 };
        (w + legend_width(&self.names), h + title)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<(), String> {
        let body = titled(root, self.title)?;
        let width = body.dim_in_pixel().0 - legend_width(&self.names);
        let (plots, legend) = body.split_horizontally(width);
        for (cell, (axes, series)) in plots
            .split_evenly(grid(self.panels.len()))
            .iter()
            .zip(self.panels)
        {
            self.panel(cell, axes, series)?;
        }
        let entries: Vec<(&str, Mark)> = self
            .names
            .iter()
            .enumerate()
            .map(|(i, n)| (*n, Mark::Line(colour(i))))
            .collect();
        draw_legend(&legend, &entries)
    }
}

impl Lines<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        axes: &Axes,
        series: &[Series],
    ) -> Result<(), String> {
        let points = || series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = widen(span(points().map(|p| p.0)), 0.02);
        let (y0, y1) = axes
            .y_range
            .unwrap_or_else(|| widen(span(points().map(|p| p.1)), 0.06));
        let mut chart = ChartBuilder::on(area)
            .caption(&axes.title, (FONT, CAPTION))
            .margin(14)
            .x_label_area_size(56)
            .y_label_area_size(76)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(msg)?;
        axes_mesh(&mut chart, axes)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(msg)?;
        for s in series {
            let i = self.names.iter().position(|n| *n == s.name);
            let c = colour(i.expect("every series is named in the legend"));
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(3)))
                .map_err(msg)?;
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(msg)?;
        }
        Ok(())
    }
}

// ---- grouped bars -------------------------------------------------------------------------

pub struct Bars<'a> {
    axes: &'a Axes,
    categories: &'a [String],
    bars: &'a [Group],
}

impl<'a> Bars<'a> {
    pub fn new(axes: &'a Axes, categories: &'a [String], bars: &'a [Group]) -> Bars<'a> {
        Bars {
            axes,
            categories,
            bars,
        }
    }
}

impl Figure for Bars<'_> {
    fn size(&self) -> (u32, u32) {
        let per_category =
            (40 * self.bars.len() as u32 + 40).max(longest(self.categories) * CHAR_PX);
        let plot = (per_category * self.categories.len() as u32 + 120).max(800);
        (plot + legend_width(self.bars.iter().map(|g| &g.name)), 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<(), String> {
        let body = titled(root, "")?;
        let width = body.dim_in_pixel().0 - legend_width(self.bars.iter().map(|g| &g.name));
        let (plot, legend) = body.split_horizontally(width);
        let values = || self.bars.iter().flat_map(|g| g.values.iter().copied());
        let (y0, y1) = self.axes.y_range.unwrap_or_else(|| {
            let (lo, hi) = span(values());
            (lo.min(0.0) * 1.12, hi.max(0.0) * 1.12)
        });
        let (y0, y1) = if y1 > y0 {
            (y0, y1)
        } else {
            widen((y0, y1), 0.0)
        };
        let mut chart =
            categorical_chart(&plot, self.axes, Categories::new(self.categories), y0..y1)?;
        let width = 0.8 / self.bars.len() as f64;
        let value_font =
            TextStyle::from((FONT, VALUE).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        for (j, g) in self.bars.iter().enumerate() {
            let c = colour(j);
            let left = |i: usize| i as f64 - 0.4 + j as f64 * width;
            chart
                .draw_series(g.values.iter().enumerate().map(|(i, &v)| {
                    Rectangle::new(
                        [(left(i) + 0.04 * width, 0.0), (left(i) + 0.96 * width, v)],
                        c.filled(),
                    )
                }))
                .map_err(msg)?;
            chart
                .draw_series(g.values.iter().enumerate().map(|(i, &v)| {
                    EmptyElement::at((left(i) + width / 2.0, v))
                        + Text::new(format!("{v:.2}"), (0, -3), value_font.clone())
                }))
                .map_err(msg)?;
        }
        let entries: Vec<(&str, Mark)> = self
            .bars
            .iter()
            .enumerate()
            .map(|(i, g)| (g.name.as_str(), Mark::Swatch(colour(i))))
            .collect();
        draw_legend(&legend, &entries)
    }
}

// ---- box plots ----------------------------------------------------------------------------

pub struct Boxes<'a> {
    axes: &'a Axes,
    groups: &'a [Group],
    stats: Vec<BoxStats>,
}

impl<'a> Boxes<'a> {
    pub fn new(axes: &'a Axes, groups: &'a [Group], stats: Vec<BoxStats>) -> Boxes<'a> {
        Boxes {
            axes,
            groups,
            stats,
        }
    }

    fn names(&self) -> Vec<String> {
        self.groups.iter().map(|g| g.name.clone()).collect()
    }
}

const BOX_LEGEND: [&str; 2] = ["median", "mean"];

impl Figure for Boxes<'_> {
    fn size(&self) -> (u32, u32) {
        let per_group = (longest(self.names()) * CHAR_PX).max(140);
        let plot = (per_group * self.groups.len() as u32 + 120).max(800);
        (plot + legend_width(BOX_LEGEND), 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<(), String> {
        let body = titled(root, "")?;
        let width = body.dim_in_pixel().0 - legend_width(BOX_LEGEND);
        let (plot, legend) = body.split_horizontally(width);
        let (y0, y1) = self.axes.y_range.unwrap_or_else(|| {
            widen(
                span(self.groups.iter().flat_map(|g| g.values.iter().copied())),
                0.06,
            )
        });
        let mut chart = categorical_chart(&plot, self.axes, Categories::new(self.names()), y0..y1)?;
        let half = 0.28;
        for (i, (g, s)) in self.groups.iter().zip(&self.stats).enumerate() {
            let (x, c) = (i as f64, colour(i));
            let line = |points: Vec<(f64, f64)>, width: u32| {
                PathElement::new(points, c.stroke_width(width))
            };
            chart
                .draw_series([
                    line(vec![(x, s.q3), (x, s.whisker_high)], 2),
                    line(vec![(x, s.q1), (x, s.whisker_low)], 2),
                    line(
                        vec![
                            (x - half / 2.0, s.whisker_high),
                            (x + half / 2.0, s.whisker_high),
                        ],
                        2,
                    ),
                    line(
                        vec![
                            (x - half / 2.0, s.whisker_low),
                            (x + half / 2.0, s.whisker_low),
                        ],
                        2,
                    ),
                ])
                .map_err(msg)?;
            chart
                .draw_series([
                    Rectangle::new([(x - half, s.q1), (x + half, s.q3)], c.mix(0.3).filled()),
                    Rectangle::new([(x - half, s.q1), (x + half, s.q3)], c.stroke_width(2)),
                ])
                .map_err(msg)?;
            chart
                .draw_series([PathElement::new(
                    vec![(x - half, s.median), (x + half, s.median)],
                    BLACK.stroke_width(3),
                )])
                .map_err(msg)?;
            chart
                .draw_series([Cross::new((x, s.mean), 6, BLACK.stroke_width(2))])
                .map_err(msg)?;
            chart
                .draw_series(
                    g.values
                        .iter()
                        .filter(|v| **v < s.whisker_low || **v > s.whisker_high)
                        .map(|&v| Circle::new((x, v), 4, c.stroke_width(2))),
                )
                .map_err(msg)?;
        }
        draw_legend(
            &legend,
            &[(BOX_LEGEND[0], Mark::Median), (BOX_LEGEND[1], Mark::Mean)],
        )
    }
}

// ---- heatmaps -----------------------------------------------------------------------------

pub struct Heatmaps<'a> {
    title: &'a str,
    panels: &'a [Matrix],
    /// The colour scale of the panels that do not fix their own.
    shared: (f64, f64),
}

impl<'a> Heatmaps<'a> {
    pub fn new(title: &'a str, panels: &'a [Matrix]) -> Heatmaps<'a> {
        let shared = span(
            panels
                .iter()
                .flat_map(|m| m.values.iter().flatten().copied()),
        );
        Heatmaps {
            title,
            panels,
            shared,
        }
    }

    fn row_label_area(&self) -> u32 {
        longest(self.panels.iter().flat_map(|m| &m.rows)) * CHAR_PX + 20
    }

    /// Column labels too wide for a cell stand upright; the label area then grows to fit them.
    fn col_label_area(&self) -> (u32, bool) {
        let widest = longest(self.panels.iter().flat_map(|m| &m.cols)) * CHAR_PX;
        if widest > CELL - 10 {
            (widest + 16, true)
        } else {
            (40, false)
        }
    }

    fn panel_size(&self) -> (u32, u32) {
        let rows = self.panels.iter().map(|m| m.rows.len()).max().unwrap_or(1) as u32;
        let cols = self.panels.iter().map(|m| m.cols.len()).max().unwrap_or(1) as u32;
        (
            self.row_label_area() + cols * CELL + 56,
            self.col_label_area().0 + rows * CELL + 64,
        )
    }
}

/// White through blue: `t` in 0..1.
fn shade(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    RGBColor(mix(247, 8), mix(251, 48), mix(255, 107))
}

impl Figure for Heatmaps<'_> {
    fn size(&self) -> (u32, u32) {
        let (w, h) = self.panel_size();
        let (rows, cols) = grid(self.panels.len());
        let title = if self.title.is_empty() { 0 } else { 50 };
        (w * cols as u32, h * rows as u32 + title)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<(), String> {
        let body = titled(root, self.title)?;
        for (area, m) in body
            .split_evenly(grid(self.panels.len()))
            .iter()
            .zip(self.panels)
        {
            self.panel(area, m)?;
        }
        Ok(())
    }
}

impl Heatmaps<'_> {
    fn panel<DB: DrawingBackend>(&self, area: &Area<DB>, m: &Matrix) -> Result<(), String> {
        let (r, c) = (m.rows.len(), m.cols.len());
        let (lo, hi) = m.range.unwrap_or(self.shared);
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            widen((lo, hi), 0.0)
        };
        let (x_area, upright) = self.col_label_area();
        let mut chart = ChartBuilder::on(area)
            .caption(&m.title, (FONT, CAPTION))
            .margin(14)
            .margin_right(30)
            .x_label_area_size(x_area)
            .y_label_area_size(self.row_label_area())
            .build_cartesian_2d(
                Categories::new(&m.cols),
                Categories::new(m.rows.iter().rev()),
            )
            .map_err(msg)?;
        // Row 0 is drawn at the top: the y axis lists the rows bottom up.
        let y_of = |i: usize| (r - 1 - i) as f64;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style((FONT, TICK))
            .x_label_formatter(&|_| String::new())
            .draw()
            .map_err(msg)?;
        // Column labels are drawn here rather than by the mesh, which centres upright labels
        // on the axis and so half under the cells.
        let (col_font, gap) = if upright {
            let font = (FONT, TICK).into_font().transform(FontTransform::Rotate90);
            (
                TextStyle::from(font).pos(Pos::new(HPos::Left, VPos::Center)),
                12,
            )
        } else {
            let font = (FONT, TICK).into_font();
            (
                TextStyle::from(font).pos(Pos::new(HPos::Center, VPos::Top)),
                8,
            )
        };
        let base = area.get_base_pixel();
        for (j, name) in m.cols.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(j as f64, -0.5));
            area.draw(&Text::new(
                name.clone(),
                (x - base.0, y - base.1 + gap),
                col_font.clone(),
            ))
            .map_err(msg)?;
        }
        let cells = (0..r).flat_map(|i| (0..c).map(move |j| (i, j)));
        let t = |v: f64| (v - lo) / (hi - lo);
        chart
            .draw_series(cells.clone().map(|(i, j)| {
                let (x, y) = (j as f64, y_of(i));
                Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    shade(t(m.values[i][j])).filled(),
                )
            }))
            .map_err(msg)?;
        chart
            .draw_series(cells.map(|(i, j)| {
                let v = m.values[i][j];
                let ink = if t(v) > 0.5 { WHITE } else { BLACK };
                let font = (FONT, VALUE + 3)
                    .into_font()
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                Text::new(format!("{v:.2}"), (j as f64, y_of(i)), font)
            }))
            .map_err(msg)?;
        Ok(())
    }
}
