//! Line plots as PNG that a reader understands on their own: a title, axis names with units,
//! a legend inside the plot and error bars where a series has a spread (seeds). Drawn with
//! `plotters` into an RGB buffer that `image` encodes; text uses a TrueType font found at run
//! time ([`font_file`]), DejaVu Sans from Debian's `fonts-dejavu-core` by default.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
/// Series colours, in order (and their names for legends).
pub const PALETTE: [([u8; 3], &str); 20] = [
    ([31, 119, 180], "blue"),
    ([255, 127, 14], "orange"),
    ([44, 160, 44], "green"),
    ([214, 39, 40], "red"),
    ([148, 103, 189], "purple"),
    ([140, 86, 75], "brown"),
    ([227, 119, 194], "pink"),
    ([127, 127, 127], "grey"),
    ([188, 189, 34], "olive"),
    ([23, 190, 207], "cyan"),
    ([174, 199, 232], "light blue"),
    ([255, 187, 120], "light orange"),
    ([152, 223, 138], "light green"),
    ([255, 152, 150], "light red"),
    ([197, 176, 213], "light purple"),
    ([196, 156, 148], "light brown"),
    ([247, 182, 210], "light pink"),
    ([199, 199, 199], "light grey"),
    ([219, 219, 141], "light olive"),
    ([158, 218, 229], "light cyan"),
];

/// "blue = a, orange = b": which colour is which series.
pub fn legend(series: &[Series]) -> String {
    series
        .iter()
        .enumerate()
        .map(|(k, s)| format!("{} = {}", PALETTE[k % PALETTE.len()].1, s.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One line: points (x, y); a missing y breaks the line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, Option<f64>)>,
    /// Error bar half-heights, one per point (empty: no error bars), e.g. the standard
    /// deviation over training seeds.
    pub spread: Vec<Option<f64>>,
}

impl Series {
    /// Each point's (y − spread, y + spread), where both exist.
    fn bars(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.points
            .iter()
            .zip(&self.spread)
            .filter_map(|(&(x, y), s)| Some((x, y? - (*s)?, y? + (*s)?)))
            .filter(|(_, lo, hi)| lo.is_finite() && hi.is_finite())
    }
}

/// What a plot shows: its title, its axes' names (with units) and its lines.
#[derive(Debug, Clone, Copy)]
pub struct Chart<'a> {
    /// The title, above the plot.
    pub title: &'a str,
    /// The x axis' name, with its unit.
    pub x_label: &'a str,
    /// The y axis' name, with its unit.
    pub y_label: &'a str,
    /// The lines.
    pub series: &'a [Series],
    /// Draw y on a log scale (used only when every value is positive).
    pub log_y: bool,
}

/// Where the plot font is looked up: `$SYNERGY_PLOT_FONT`, then Debian's DejaVu Sans.
pub fn font_file() -> PathBuf {
    std::env::var_os("SYNERGY_PLOT_FONT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"))
}

/// Register the font with plotters once per process (its bytes live as long as the process).
fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let file = font_file();
        let bytes = std::fs::read(&file).map_err(|e| {
            format!(
                "plots need a TrueType font and {} cannot be read ({e}): install Debian's \
                 fonts-dejavu-core (scripts/setup does) or point SYNERGY_PLOT_FONT at a .ttf",
                file.display()
            )
        })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{} is not a TrueType font", file.display()))
    })
    .clone()
}

/// Tick label text: short, with an exponent for tiny or huge values.
fn label(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.1e}")
    } else if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}").trim_end_matches('0').to_string()
    }
}

/// The ranges a chart covers: x over every point, y over every finite value and error bar.
fn extent(series: &[Series]) -> Option<((f64, f64), (f64, f64))> {
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let xs: Vec<f64> = pts().map(|p| p.0).filter(|v| v.is_finite()).collect();
    let mut ys: Vec<f64> = pts()
        .filter_map(|p| p.1)
        .filter(|v| v.is_finite())
        .collect();
    ys.extend(
        series
            .iter()
            .flat_map(|s| s.bars().flat_map(|(_, a, b)| [a, b])),
    );
    if xs.is_empty() || ys.is_empty() {
        return None;
    }
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(((min(&xs), max(&xs)), (min(&ys), max(&ys))))
}

/// How hard a plot's PNG is compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Png {
    /// Best compression: the plots a study ships by the hundred.
    Smallest,
    /// Fast compression, about twice the bytes: a model's own loss plot, written by every
    /// `train` (at best compression it took 8 of a 1-epoch train's 46 ms).
    Quick,
}

/// Draw the chart into a `width × height` PNG at `path` (written through a temporary
/// sibling), at best compression.
pub fn line_plot(path: &Path, chart: &Chart<'_>, width: u32, height: u32) -> Result<(), String> {
    line_plot_as(path, chart, width, height, Png::Smallest)
}

/// [`line_plot`] with the PNG compressed as `png` says.
pub fn line_plot_as(
    path: &Path,
    chart: &Chart<'_>,
    width: u32,
    height: u32,
    png: Png,
) -> Result<(), String> {
    let Some(((x0, mut x1), (mut y0, mut y1))) = extent(chart.series) else {
        return Err("nothing to plot".into());
    };
    font()?;
    if (x1 - x0).abs() < 1e-12 {
        x1 = x0 + 1.0;
    }
    // A little room either side, so end points, markers and error bars are not cut.
    let x_pad = 0.03 * (x1 - x0);
    let (x0, x1) = (x0 - x_pad, x1 + x_pad);
    let mut px = vec![255u8; width as usize * height as usize * 3];
    let log = chart.log_y && y0 > 0.0;
    // Room above the data for the legend (one row per series that has points), so it covers
    // no line.
    let rows = chart
        .series
        .iter()
        .filter(|s| s.points.iter().any(|p| p.1.is_some_and(f64::is_finite)))
        .count() as f64;
    let legend_room = 0.07 * rows;
    let drawn = if log {
        let top = y1 * 1.3 * (y1 * 1.3 / (y0 / 1.3)).powf(legend_room);
        draw(
            &mut px,
            (width, height),
            chart,
            x0..x1,
            (y0 / 1.3..top).log_scale(),
        )
    } else {
        if y0 > 0.0 && y0 < 0.5 * y1 {
            y0 = 0.0;
        }
        if (y1 - y0).abs() < 1e-12 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        let top = y1 + pad + legend_room * (y1 - y0);
        draw(&mut px, (width, height), chart, x0..x1, y0 - pad..top)
    };
    drawn.map_err(|e| format!("cannot draw {}: {e}", path.display()))?;
    let tmp = path.with_extension("png.tmp");
    // Adaptive filters: plots are mostly flat colour.
    let compression = match png {
        Png::Smallest => image::codecs::png::CompressionType::Best,
        Png::Quick => image::codecs::png::CompressionType::Fast,
    };
    let encoded = std::fs::File::create(&tmp).and_then(|file| {
        use image::ImageEncoder as _;
        image::codecs::png::PngEncoder::new_with_quality(
            std::io::BufWriter::new(file),
            compression,
            image::codecs::png::FilterType::Adaptive,
        )
        .write_image(&px, width, height, image::ExtendedColorType::Rgb8)
        .map_err(std::io::Error::other)
    });
    if let Err(e) = encoded {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("cannot write {}: {e}", path.display()));
    }
    std::fs::rename(&tmp, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn draw<Y>(
    px: &mut [u8],
    size: (u32, u32),
    chart: &Chart<'_>,
    x: std::ops::Range<f64>,
    y: Y,
) -> Result<(), Box<dyn std::error::Error + 'static>>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let root = BitMapBackend::with_buffer(px, size).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    // Integer x values (latent sizes) get a tick each; plotters' own choice otherwise.
    let xs: Vec<f64> = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let integral = xs.iter().all(|v| v.fract() == 0.0);
    let (lo, hi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let x_ticks = if integral && hi - lo <= 20.0 {
        (hi - lo) as usize + 1
    } else {
        10
    };
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_labels(x_ticks)
        .y_labels(8)
        .x_label_formatter(&|v| label(*v))
        .y_label_formatter(&|v| label(*v))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, s) in chart.series.iter().enumerate() {
        let [r, g, b] = PALETTE[k % PALETTE.len()].0;
        let colour = RGBColor(r, g, b);
        // A missing or non-finite y breaks the line into runs.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            match y.filter(|v| v.is_finite()) {
                Some(y) => runs.last_mut().map_or((), |run| run.push((x, y))),
                None => runs.push(Vec::new()),
            }
        }
        let mut labelled = false;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            let line = c
                .draw_series(LineSeries::new(run.clone(), colour.stroke_width(3)))
                .map_err(|e| e.to_string())?;
            if !labelled {
                line.label(s.name.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
                labelled = true;
            }
            if run.len() <= 40 {
                c.draw_series(run.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                    .map_err(|e| e.to_string())?;
            }
        }
        for (x, lo, hi) in s.bars() {
            c.draw_series(std::iter::once(PathElement::new(
                vec![(x, lo), (x, hi)],
                colour.stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
            for end in [lo, hi] {
                let cap = c.backend_coord(&(x, end));
                root.draw(&PathElement::new(
                    vec![(cap.0 - 6, cap.1), (cap.0 + 6, cap.1)],
                    colour.stroke_width(1),
                ))?;
            }
        }
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart<'a>(title: &'a str, series: &'a [Series]) -> Chart<'a> {
        Chart {
            title,
            x_label: "latent size d_z",
            y_label: "MSE (deg²)",
            series,
            log_y: false,
        }
    }

    fn line(name: &str, k: f64) -> Series {
        Series {
            name: name.into(),
            points: (2..=9).map(|x| (x as f64, Some(k * x as f64))).collect(),
            spread: Vec::new(),
        }
    }

    /// Pixels darker than mid-grey in rows `rows` (text is drawn in black).
    fn ink(img: &image::RgbImage, rows: std::ops::Range<u32>) -> usize {
        rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&v| v < 100))
            .count()
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(label(2.5), "2.5");
        assert_eq!(label(300.0), "300");
        assert_eq!(label(0.0001), "1.0e-4");
        assert_eq!(label(0.0), "0");
    }

    #[test]
    fn a_plot_has_each_series_colour_a_title_and_axis_names() {
        let dir = tempfile::tempdir().expect("tempdir");
        let (titled, bare) = (dir.path().join("t.png"), dir.path().join("b.png"));
        let series = [line("a", 1.0), line("b", 2.0)];
        line_plot(&titled, &chart("Reconstruction error", &series), 500, 350).expect("plots");
        let img = image::open(&titled).expect("png").to_rgb8();
        for (colour, _) in &PALETTE[..2] {
            let n = img.pixels().filter(|p| p.0 == *colour).count();
            assert!(n > 100, "{colour:?}: {n} pixels");
        }
        // The title's text is ink in the top band; without a title (the control) it is white.
        let untitled = Chart {
            title: "",
            ..chart("", &series)
        };
        line_plot(&bare, &untitled, 500, 350).expect("plots");
        let plain = image::open(&bare).expect("png").to_rgb8();
        assert!(ink(&img, 0..30) > 50, "title ink {}", ink(&img, 0..30));
        assert!(ink(&plain, 0..30) < ink(&img, 0..30) / 4);
        // The x axis' name sits in the bottom band, below the tick labels.
        assert!(
            ink(&img, 330..350) > 30,
            "x name ink {}",
            ink(&img, 330..350)
        );
        assert!(line_plot(&titled, &chart("empty", &[]), 400, 300).is_err());
    }

    #[test]
    fn a_quick_png_has_the_smallest_ones_pixels_in_more_bytes() {
        let dir = tempfile::tempdir().expect("tempdir");
        let (small, quick) = (dir.path().join("s.png"), dir.path().join("q.png"));
        let series = [line("a", 1.0), line("b", 2.0)];
        let c = chart("Training loss", &series);
        line_plot_as(&small, &c, 500, 350, Png::Smallest).expect("plots");
        line_plot_as(&quick, &c, 500, 350, Png::Quick).expect("plots");
        let pixels = |p: &Path| image::open(p).expect("png").to_rgb8().into_raw();
        assert_eq!(pixels(&small), pixels(&quick));
        let bytes = |p: &Path| std::fs::metadata(p).expect("file").len();
        assert!(
            bytes(&quick) > bytes(&small),
            "{} vs {}",
            bytes(&quick),
            bytes(&small)
        );
    }

    #[test]
    fn error_bars_widen_the_range_and_are_drawn() {
        let dir = tempfile::tempdir().expect("tempdir");
        let (bare, barred) = (dir.path().join("a.png"), dir.path().join("b.png"));
        let flat = Series {
            name: "a".into(),
            points: vec![(1.0, Some(5.0)), (2.0, Some(5.0))],
            spread: Vec::new(),
        };
        let with = Series {
            spread: vec![Some(2.0), Some(2.0)],
            ..flat.clone()
        };
        line_plot(&bare, &chart("t", &[flat]), 300, 200).expect("plots");
        line_plot(&barred, &chart("t", &[with]), 300, 200).expect("plots");
        let blue = |p: &Path| {
            let img = image::open(p).expect("png").to_rgb8();
            // Rows holding a series pixel: a flat line covers a few, bars many more.
            (0..img.height())
                .filter(|&y| (0..img.width()).any(|x| img.get_pixel(x, y).0 == PALETTE[0].0))
                .count()
        };
        assert!(
            blue(&barred) > blue(&bare) + 20,
            "{} vs {}",
            blue(&barred),
            blue(&bare)
        );
    }
}
