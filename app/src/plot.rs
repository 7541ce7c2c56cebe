//! Line plots as PNG, drawn pixel by pixel: axes, grid, numeric tick labels (a built-in 3×5
//! digit font, scaled) and one coloured line with markers (and optional error bars) per series. Titles, axis names and
//! the legend belong to the page that shows the plot (the sweep report), which has real text.

use std::path::Path;

/// Series colours, in order (and their names for legends).
pub const PALETTE: [([u8; 3], &str); 8] = [
    ([31, 119, 180], "blue"),
    ([255, 127, 14], "orange"),
    ([44, 160, 44], "green"),
    ([214, 39, 40], "red"),
    ([148, 103, 189], "purple"),
    ([140, 86, 75], "brown"),
    ([227, 119, 194], "pink"),
    ([127, 127, 127], "grey"),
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

/// 3×5 glyphs for tick labels, rows top to bottom, 3 bits each (MSB left).
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        'e' => [0, 7, 7, 4, 7],
        _ => return None,
    })
}

struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3], thick: i64) {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let (x, y) = (
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
            for dx in -(thick / 2)..=(thick / 2) {
                for dy in -(thick / 2)..=(thick / 2) {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }

    fn text(&mut self, s: &str, x: i64, y: i64, scale: i64, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let Some(rows) = glyph(ch) else { continue };
            let ox = x + k as i64 * 4 * scale;
            for (r, bits) in rows.iter().enumerate() {
                for b in 0..3 {
                    if bits & (4 >> b) != 0 {
                        for sx in 0..scale {
                            for sy in 0..scale {
                                self.set(ox + b * scale + sx, y + r as i64 * scale + sy, c);
                            }
                        }
                    }
                }
            }
        }
    }
}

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

/// "Nice" tick positions covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(mag * 10.0);
    let start = (lo / step).ceil() * step;
    (0..50)
        .map(|k| start + k as f64 * step)
        .take_while(|t| *t <= hi + 1e-9 * span)
        .collect()
}

/// Draw the series into a `width × height` PNG at `path`.
pub fn line_plot(path: &Path, series: &[Series], width: u32, height: u32) -> Result<(), String> {
    let (w, h) = (width as usize, height as usize);
    let mut c = Canvas::new(w, h);
    let (left, right, top, bottom) = (70.0, w as f64 - 30.0, 20.0, h as f64 - 45.0);
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let xs: Vec<f64> = pts().map(|p| p.0).collect();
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
        return Err("nothing to plot".into());
    }
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (mut y0, mut y1) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if y0 > 0.0 && y0 < 0.5 * y1 {
        y0 = 0.0;
    }
    if (y1 - y0).abs() < 1e-12 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let x_span = (x1 - x0).max(1e-12);
    let px = |x: f64| left + (x - x0) / x_span * (right - left);
    let py = |y: f64| bottom - (y - y0) / (y1 - y0) * (bottom - top);
    let grid = [225, 225, 225];
    let ink = [40, 40, 40];
    for t in ticks(y0, y1) {
        c.line((left, py(t)), (right, py(t)), grid, 1);
        let l = label(t);
        c.text(
            &l,
            left as i64 - 8 - l.len() as i64 * 8,
            py(t) as i64 - 5,
            2,
            ink,
        );
    }
    let mut xt: Vec<f64> = xs.clone();
    xt.sort_by(f64::total_cmp);
    xt.dedup();
    if xt.len() > 12 {
        xt = ticks(x0, x1);
    }
    for t in xt {
        c.line((px(t), top), (px(t), bottom), grid, 1);
        let l = label(t);
        c.text(
            &l,
            px(t) as i64 - l.len() as i64 * 4,
            bottom as i64 + 10,
            2,
            ink,
        );
    }
    c.line((left, bottom), (right, bottom), ink, 2);
    c.line((left, top), (left, bottom), ink, 2);
    for (k, s) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()].0;
        for (x, lo, hi) in s.bars() {
            c.line((px(x), py(lo)), (px(x), py(hi)), colour, 1);
            c.line((px(x) - 6.0, py(lo)), (px(x) + 6.0, py(lo)), colour, 1);
            c.line((px(x) - 6.0, py(hi)), (px(x) + 6.0, py(hi)), colour, 1);
        }
        let mut prev: Option<(f64, f64)> = None;
        for &(x, y) in &s.points {
            match y.filter(|v| v.is_finite()) {
                Some(y) => {
                    let p = (px(x), py(y));
                    if let Some(q) = prev {
                        c.line(q, p, colour, 3);
                    }
                    for dx in -4..=4 {
                        for dy in -4..=4 {
                            c.set(p.0 as i64 + dx, p.1 as i64 + dy, colour);
                        }
                    }
                    prev = Some(p);
                }
                None => prev = None,
            }
        }
    }
    let tmp = path.with_extension("png.tmp");
    image::save_buffer_with_format(
        &tmp,
        &c.px,
        width,
        height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(0.13, 0.61);
        assert_eq!(t.len(), 5);
        for (a, b) in t.iter().zip([0.2, 0.3, 0.4, 0.5, 0.6]) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
        assert_eq!(label(2.5), "2.5");
        assert_eq!(label(300.0), "300");
        assert_eq!(label(0.0001), "1.0e-4");
    }

    #[test]
    fn a_plot_has_each_series_colour() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("p.png");
        let s = |name: &str, k: f64| Series {
            name: name.into(),
            points: (2..=9).map(|x| (x as f64, Some(k * x as f64))).collect(),
            spread: Vec::new(),
        };
        line_plot(&path, &[s("a", 1.0), s("b", 2.0)], 400, 300).expect("plots");
        let img = image::open(&path).expect("png").to_rgb8();
        for (colour, _) in &PALETTE[..2] {
            let n = img.pixels().filter(|p| p.0 == *colour).count();
            assert!(n > 100, "{colour:?}: {n} pixels");
        }
        assert!(line_plot(&path, &[], 400, 300).is_err());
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
        line_plot(&bare, &[flat], 300, 200).expect("plots");
        line_plot(&barred, &[with], 300, 200).expect("plots");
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
