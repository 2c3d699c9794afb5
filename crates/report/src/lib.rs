//! `skillchain-report`: a small charting API on `plotters` for SkillChain's evaluation figures.
//!
//! Every chart is written twice from one stem: `<stem>.png` (bitmap) and `<stem>.svg` (vector),
//! each with a title, labelled axes and a legend where there is more than one thing to tell apart.
//! The kinds:
//!
//! - [`line_chart`] / [`line_chart_row`]: named series of `(x, y)` points, alone or one panel per
//!   method with a shared legend (colours follow the series name across panels);
//!   a row of more than three panels wraps into a grid of at most three columns (4: 2 × 2);
//! - [`bar_chart`]: grouped bars, one group per category, one bar per named [`Group`], values
//!   printed on the bars;
//! - [`box_plot`]: one box per [`Group`] (quartiles, median, whiskers to the furthest value within
//!   1.5 IQR, outliers as dots), the statistics of [`BoxStats`];
//! - [`heatmap`] / [`heatmap_row`]: a labelled [`Matrix`] with each cell's value printed, alone or
//!   one panel per matrix on a shared colour scale.
//!
//! Text needs a TrueType font: DejaVu Sans from the system (`fonts-dejavu-core` on Debian and
//! Ubuntu), or the file named by `SKILLCHAIN_FONT`. Without one every function fails with
//! [`ChartError::Font`] naming the paths it looked at. Empty or inconsistent input fails with
//! [`ChartError::Empty`] or [`ChartError::Invalid`] before any file is written.

mod draw;
mod font;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};
use std::path::{Path, PathBuf};

/// Title and axis labels of one chart or panel.
#[derive(Clone, Debug, Default)]
pub struct Axes {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// A fixed y range (e.g. `(0.0, 1.0)` for similarities); fitted to the data when `None`.
    pub y_range: Option<(f64, f64)>,
}

impl Axes {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Axes {
        Axes {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_range: None,
        }
    }

    /// The same axes with the y range fixed to `lo..hi`.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Axes {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A named line of `(x, y)` points, drawn in the given order.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
        }
    }
}

/// Named values: one bar per category in [`bar_chart`], or one box's sample in [`box_plot`].
#[derive(Clone, Debug)]
pub struct Group {
    pub name: String,
    pub values: Vec<f64>,
}

impl Group {
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Group {
        Group {
            name: name.into(),
            values,
        }
    }
}

/// A labelled matrix for [`heatmap`]: `values[row][col]`, rows top to bottom.
#[derive(Clone, Debug)]
pub struct Matrix {
    pub title: String,
    pub rows: Vec<String>,
    pub cols: Vec<String>,
    pub values: Vec<Vec<f64>>,
    /// The values mapped to the lightest and darkest colour; the data's span when `None`
    /// (in a row of panels, the span of all panels).
    pub range: Option<(f64, f64)>,
}

impl Matrix {
    pub fn new(
        title: impl Into<String>,
        rows: Vec<String>,
        cols: Vec<String>,
        values: Vec<Vec<f64>>,
    ) -> Matrix {
        Matrix {
            title: title.into(),
            rows,
            cols,
            values,
            range: None,
        }
    }

    /// The same matrix with its colour scale fixed to `lo..hi`.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Matrix {
        self.range = Some((lo, hi));
        self
    }
}

/// The five-number summary a box shows, plus the mean, with quartiles by linear interpolation
/// (numpy's and pandas' default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxStats {
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
    pub mean: f64,
    /// The whiskers' ends: the furthest values within 1.5 IQR of the box.
    pub whisker_low: f64,
    pub whisker_high: f64,
}

impl BoxStats {
    /// The statistics of a sample; `None` when it is empty or has a non-finite value.
    pub fn of(values: &[f64]) -> Option<BoxStats> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            let pos = q * (v.len() - 1) as f64;
            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
        };
        let (q1, q3) = (at(0.25), at(0.75));
        let reach = 1.5 * (q3 - q1);
        let inside = |x: &&f64| **x >= q1 - reach && **x <= q3 + reach;
        Some(BoxStats {
            min: v[0],
            q1,
            median: at(0.5),
            q3,
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
            whisker_low: *v.iter().find(inside).expect("the median is inside"),
            whisker_high: *v.iter().rev().find(inside).expect("the median is inside"),
        })
    }
}

/// The two files a chart was written to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Written {
    pub png: PathBuf,
    pub svg: PathBuf,
}

#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// Nothing to draw: no series, no point, no group, no cell.
    #[error("{0}: nothing to draw")]
    Empty(String),
    /// Input that does not fit together (lengths, non-finite values).
    #[error("{0}")]
    Invalid(String),
    /// No usable font for the charts' text.
    #[error("{0}")]
    Font(String),
    #[error("cannot create {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot draw {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
}

/// A line chart of several named series, with the legend to the right of the plot.
pub fn line_chart(stem: &Path, axes: &Axes, series: &[Series]) -> Result<Written, ChartError> {
    let panels = [(axes.clone(), series.to_vec())];
    draw::check_lines(&panels)?;
    write(stem, &draw::Lines::new("", &panels))
}

/// Line charts side by side, one per `(axes, series)` panel, under one title and one legend;
/// a series name has the same colour in every panel. More than three panels wrap into a grid of
/// at most three columns.
pub fn line_chart_row(
    stem: &Path,
    title: &str,
    panels: &[(Axes, Vec<Series>)],
) -> Result<Written, ChartError> {
    draw::check_lines(panels)?;
    write(stem, &draw::Lines::new(title, panels))
}

/// Grouped bars: along x one group per category, in it one bar per [`Group`] (its
/// `values[i]` is the bar of `categories[i]`), each bar labelled with its value.
pub fn bar_chart(
    stem: &Path,
    axes: &Axes,
    categories: &[impl AsRef<str>],
    bars: &[Group],
) -> Result<Written, ChartError> {
    let categories: Vec<String> = categories.iter().map(|c| c.as_ref().to_string()).collect();
    draw::check_bars(axes, &categories, bars)?;
    write(stem, &draw::Bars::new(axes, &categories, bars))
}

/// One box per group, from its values (see [`BoxStats`]).
pub fn box_plot(stem: &Path, axes: &Axes, groups: &[Group]) -> Result<Written, ChartError> {
    let boxes = draw::check_boxes(axes, groups)?;
    write(stem, &draw::Boxes::new(axes, groups, boxes))
}

/// A heatmap of one labelled matrix, each cell annotated with its value.
pub fn heatmap(stem: &Path, matrix: &Matrix) -> Result<Written, ChartError> {
    heatmap_row(stem, "", std::slice::from_ref(matrix))
}

/// Heatmaps side by side under one title, one panel per matrix, on one colour scale unless a
/// matrix fixes its own. More than three panels wrap into a grid of at most three columns.
pub fn heatmap_row(stem: &Path, title: &str, panels: &[Matrix]) -> Result<Written, ChartError> {
    draw::check_matrices(title, panels)?;
    write(stem, &draw::Heatmaps::new(title, panels))
}

/// A chart that can be drawn on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_owned();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

fn write(stem: &Path, figure: &impl Figure) -> Result<Written, ChartError> {
    font::ensure_registered()?;
    if let Some(parent) = stem.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| ChartError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    let written = Written {
        png: with_extension(stem, "png"),
        svg: with_extension(stem, "svg"),
    };
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| ChartError::Draw { path, message }
    };
    {
        let png = BitMapBackend::new(&written.png, figure.size()).into_drawing_area();
        figure.draw(&png).map_err(failed(&written.png))?;
        png.present()
            .map_err(|e| e.to_string())
            .map_err(failed(&written.png))?;
    }
    {
        let svg = SVGBackend::new(&written.svg, figure.size()).into_drawing_area();
        figure.draw(&svg).map_err(failed(&written.svg))?;
        svg.present()
            .map_err(|e| e.to_string())
            .map_err(failed(&written.svg))?;
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_written(w: &Written) {
        for path in [&w.png, &w.svg] {
            let len = std::fs::metadata(path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
                .len();
            assert!(len > 1000, "{} has only {len} bytes", path.display());
        }
        let png = std::fs::read(&w.png).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(&w.svg).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<text"),
            "{svg:.200}"
        );
    }

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("provider-{i}")).collect()
    }

    #[test]
    fn line_charts_alone_and_in_a_row() {
        let d = tempfile::tempdir().unwrap();
        let series = vec![
            Series::new(
                "rising",
                (0..30).map(|i| (i as f64, i as f64 / 10.0)).collect(),
            ),
            Series::new("flat", vec![(0.0, 1.0), (29.0, 1.0)]),
        ];
        let axes = Axes::new("Reputation", "task", "reputation").with_y_range(0.0, 4.0);
        assert_written(&line_chart(&d.path().join("nested/line"), &axes, &series).unwrap());
        let panels = vec![(axes.clone(), series.clone()), (axes, series[..1].to_vec())];
        assert_written(&line_chart_row(&d.path().join("row"), "Two panels", &panels).unwrap());

        let e = line_chart(&d.path().join("none"), &Axes::new("Nothing", "x", "y"), &[]);
        assert_eq!(
            e.unwrap_err().to_string(),
            "line chart \"Nothing\": no series: nothing to draw"
        );
        let pointless = [Series::new("a", vec![])];
        let e = line_chart(
            &d.path().join("none"),
            &Axes::new("P", "x", "y"),
            &pointless,
        );
        assert!(matches!(e, Err(ChartError::Empty(_))));
        let nan = [Series::new("a", vec![(0.0, f64::NAN)])];
        let e = line_chart(&d.path().join("none"), &Axes::new("N", "x", "y"), &nan);
        assert!(e.unwrap_err().to_string().contains("series \"a\""));
        assert!(line_chart_row(&d.path().join("none"), "empty row", &[]).is_err());
        assert!(
            !d.path().join("none.png").exists(),
            "nothing written on error"
        );
    }

    #[test]
    fn bar_chart_groups_bars_by_category() {
        let d = tempfile::tempdir().unwrap();
        let axes = Axes::new("Similarity", "provider", "mean similarity").with_y_range(0.0, 1.0);
        let bars = vec![
            Group::new("lcs", vec![0.9, 0.85, 0.8, 0.4]),
            Group::new("tfidf", vec![0.95, 0.9, 0.9, 0.9]),
        ];
        assert_written(&bar_chart(&d.path().join("bars"), &axes, &names(4), &bars).unwrap());

        let e = bar_chart(&d.path().join("x"), &axes, &names(4), &[]).unwrap_err();
        assert!(matches!(e, ChartError::Empty(_)), "{e}");
        let e = bar_chart(&d.path().join("x"), &axes, &names(3), &bars).unwrap_err();
        assert_eq!(
            e.to_string(),
            "bar chart \"Similarity\": bars \"lcs\" have 4 values for 3 categories"
        );
        let none: [&str; 0] = [];
        assert!(bar_chart(&d.path().join("x"), &axes, &none, &bars).is_err());
    }

    #[test]
    fn box_plot_draws_one_box_per_group() {
        let d = tempfile::tempdir().unwrap();
        let axes = Axes::new("Latency", "provider", "latency (ms)");
        let groups = vec![
            Group::new("a", vec![1800.0, 1900.0, 2000.0, 2100.0, 5200.0]),
            Group::new("b", vec![1500.0]),
        ];
        assert_written(&box_plot(&d.path().join("box"), &axes, &groups).unwrap());
        assert!(matches!(
            box_plot(&d.path().join("x"), &axes, &[]),
            Err(ChartError::Empty(_))
        ));
        let e = box_plot(&d.path().join("x"), &axes, &[Group::new("silent", vec![])]);
        assert_eq!(
            e.unwrap_err().to_string(),
            "box plot \"Latency\": group \"silent\" has no values: nothing to draw"
        );
    }

    #[test]
    fn panels_wrap_into_at_most_three_columns() {
        let layout: Vec<(usize, usize)> = (1..=7).map(draw::grid).collect();
        assert_eq!(
            layout,
            [(1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (2, 3), (3, 3)]
        );
    }

    #[test]
    fn box_stats_match_numpy() {
        let s = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap();
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (1.0, 2.0, 3.0, 4.0, 100.0)
        );
        assert_eq!((s.whisker_low, s.whisker_high), (1.0, 4.0));
        assert_eq!(s.mean, 22.0);
        assert_eq!(BoxStats::of(&[1.0, 2.0]).unwrap().median, 1.5);
        assert_eq!(BoxStats::of(&[]), None);
        assert_eq!(BoxStats::of(&[f64::INFINITY]), None);
    }

    #[test]
    fn heatmaps_alone_and_in_a_row() {
        let d = tempfile::tempdir().unwrap();
        let m = Matrix::new(
            "lcs",
            names(4),
            names(4),
            (0..4)
                .map(|i| (0..4).map(|j| if i == j { 1.0 } else { 0.5 }).collect())
                .collect(),
        )
        .with_range(0.0, 1.0);
        assert_written(&heatmap(&d.path().join("one"), &m).unwrap());
        let row = [m.clone(), m.clone(), m.clone()];
        assert_written(&heatmap_row(&d.path().join("row"), "Task 17", &row).unwrap());
        let svg = std::fs::read_to_string(d.path().join("row.svg")).unwrap();
        assert!(svg.contains("0.50") && svg.contains("Task 17"));

        assert!(matches!(
            heatmap_row(&d.path().join("x"), "none", &[]),
            Err(ChartError::Empty(_))
        ));
        let mut ragged = m.clone();
        ragged.values[2].pop();
        let e = heatmap(&d.path().join("x"), &ragged).unwrap_err();
        assert_eq!(
            e.to_string(),
            "heatmap \"lcs\": row 3 has 3 values for 4 columns"
        );
        let empty = Matrix::new("void", vec![], vec![], vec![]);
        assert!(matches!(
            heatmap(&d.path().join("x"), &empty),
            Err(ChartError::Empty(_))
        ));
    }
}
