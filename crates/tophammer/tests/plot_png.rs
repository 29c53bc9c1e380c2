//! Plots: the PNG has the asked size and visibly drawn content (decoded with the `image` crate),
//! SVG output is written, flat and long series are handled, and min/max decimation keeps peaks.

use std::path::PathBuf;
use tophammer::plot::{decimate_min_max, line_plot, Figure, Panel, Series};

fn out(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// Fraction of pixels that are not white, and the number of distinct colours.
fn ink(path: &std::path::Path, w: u32, h: u32) -> (f64, usize) {
    let img = image::open(path).unwrap().to_rgb8();
    assert_eq!(
        img.dimensions(),
        (w, h),
        "PNG size: measured {:?}, expected {:?}",
        img.dimensions(),
        (w, h)
    );
    let non_white = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    (non_white as f64 / (w * h) as f64, colours.len())
}

fn stress_wave() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-6).collect();
    let s: Vec<f64> = t
        .iter()
        .map(|&t| -200e6 * (-((t - 4e-4) / 5e-5).powi(2)).exp())
        .collect();
    let d: Vec<f64> = t.iter().map(|&t| 1e3 * (1e4 * t).sin()).collect();
    (t, s, d)
}

#[test]
fn stacked_png_has_the_right_size_and_is_not_blank() {
    let (t, s, d) = stress_wave();
    let s2: Vec<f64> = s.iter().map(|v| 0.5 * v).collect();
    let fig = Figure {
        width_px: 900,
        height_px: 700,
        ..Figure::new(
            "Stress wave and boundary damping",
            "t [s]",
            vec![
                Panel {
                    y_label: "stress [Pa]".into(),
                    series: vec![
                        Series {
                            label: "gauge 0",
                            x: &t,
                            y: &s,
                        },
                        Series {
                            label: "gauge 1",
                            x: &t,
                            y: &s2,
                        },
                    ],
                },
                Panel {
                    y_label: "damping force [N]".into(),
                    series: vec![Series {
                        label: "bit end",
                        x: &t,
                        y: &d,
                    }],
                },
            ],
        )
    };
    let path = out("plot_stacked.png");
    line_plot(&path, &fig).unwrap();
    let (fraction, colours) = ink(&path, 900, 700);
    // Axes, text and three curves cover a few percent of the image; a blank or failed drawing
    // gives 0, a filled one near 1. The bounds are loose on purpose (fonts may render a little
    // differently), and still fail for an empty or flooded image.
    assert!(
        (0.01..0.5).contains(&fraction),
        "non-white fraction: measured {fraction:.4}, expected in [0.01, 0.5)"
    );
    // Two series colours plus black text and anti-aliasing shades: many distinct colours.
    assert!(
        colours >= 10,
        "distinct colours: measured {colours}, expected >= 10"
    );
}

#[test]
fn svg_is_written_with_text_and_paths() {
    let (t, s, _) = stress_wave();
    let fig = Figure::new(
        "SVG",
        "t [s]",
        vec![Panel {
            y_label: "stress [Pa]".into(),
            series: vec![Series {
                label: "gauge",
                x: &t,
                y: &s,
            }],
        }],
    );
    let path = out("plot.svg");
    line_plot(&path, &fig).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("polyline") && svg.contains("stress [Pa]"),
        "SVG should hold a polyline and the axis label"
    );
}

#[test]
fn constant_and_long_series_plot() {
    // A flat series (zero span) and a 1e6-point series in the same figure.
    let t: Vec<f64> = (0..1_000_000).map(|k| k as f64 * 1e-6).collect();
    let flat = vec![3.5e6; t.len()];
    let zero = vec![0.0; 10];
    let noisy: Vec<f64> = t.iter().map(|&x| (3e4 * x).sin() * (1.0 + x)).collect();
    let fig = Figure::new(
        "flat and long",
        "t [s]",
        vec![
            Panel {
                y_label: "p [Pa]".into(),
                series: vec![Series {
                    label: "flat",
                    x: &t,
                    y: &flat,
                }],
            },
            Panel {
                y_label: "zero [-]".into(),
                series: vec![Series {
                    label: "zero",
                    x: &t[..10],
                    y: &zero,
                }],
            },
            Panel {
                y_label: "v [m/s]".into(),
                series: vec![Series {
                    label: "long",
                    x: &t,
                    y: &noisy,
                }],
            },
        ],
    );
    let path = out("plot_flat_long.png");
    line_plot(&path, &fig).unwrap();
    let (fraction, _) = ink(&path, fig.width_px, fig.height_px);
    assert!(
        fraction > 0.01,
        "non-white fraction: measured {fraction:.4}, expected > 0.01"
    );
}

#[test]
fn bad_figures_are_refused() {
    let x = [0.0, 1.0];
    let y = [1.0];
    let fig = Figure::new(
        "bad",
        "x",
        vec![Panel {
            y_label: "y".into(),
            series: vec![Series {
                label: "s",
                x: &x,
                y: &y,
            }],
        }],
    );
    let err = line_plot(out("bad.png"), &fig).unwrap_err().to_string();
    assert!(err.contains("2 x values but 1 y values"), "error: {err}");
    let empty = Figure::new("none", "x", vec![]);
    assert!(line_plot(out("none.png"), &empty).is_err());
    let ok = Figure::new(
        "ext",
        "x",
        vec![Panel {
            y_label: "y".into(),
            series: vec![],
        }],
    );
    let err = line_plot(out("plot.jpg"), &ok).unwrap_err().to_string();
    assert!(err.contains(".png or .svg"), "error: {err}");
}

#[test]
fn decimation_keeps_extremes_and_bounds_the_point_count() {
    // 1e5 points with isolated one-sample spikes: every spike must survive decimation to 800
    // columns, and at most 2 points per column remain.
    let n = 100_000;
    let x: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let mut y: Vec<f64> = x.iter().map(|&v| (v * 1e-3).sin()).collect();
    let spikes = [(1234, 50.0), (50_000, -70.0), (99_999, 30.0), (0, -20.0)];
    for (i, v) in spikes {
        y[i] = v;
    }
    let columns = 800;
    let d = decimate_min_max(&x, &y, 0.0, (n - 1) as f64, columns);
    assert!(
        d.len() <= 2 * columns,
        "points: measured {}, expected <= {}",
        d.len(),
        2 * columns
    );
    for (i, v) in spikes {
        assert!(
            d.iter().any(|&(a, b)| a == i as f64 && b == v),
            "spike at x = {i} (y = {v}) lost by decimation"
        );
    }
    assert!(
        d.windows(2).all(|w| w[1].0 >= w[0].0),
        "decimated x stays sorted"
    );
    // Every kept point is an original point.
    assert!(d.iter().all(|&(a, b)| y[a as usize] == b));
    // Short series come back whole, non-finite points dropped.
    let short = decimate_min_max(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 0.0, 2.0, 800);
    assert_eq!(short, vec![(0.0, 1.0), (2.0, 3.0)]);
}

#[test]
fn a_zigzag_curve_stays_inside_its_panel() {
    // A decimated high-frequency curve zigzags between its extremes in every pixel column. No
    // pixel of the curve's colour may appear in the title band (top 35 rows) or under the x
    // axis labels (bottom 20 rows): wide-line miter joins would put spikes there.
    let t: Vec<f64> = (0..200_000).map(|k| k as f64 * 1e-6).collect();
    let y: Vec<f64> = t.iter().map(|&x| (3e5 * x).sin()).collect();
    let fig = Figure::new(
        "zigzag",
        "t [s]",
        vec![Panel {
            y_label: "v [m/s]".into(),
            series: vec![Series {
                label: "fast",
                x: &t,
                y: &y,
            }],
        }],
    );
    let path = out("plot_zigzag.png");
    line_plot(&path, &fig).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    // Palette99 colour 0 is (230, 25, 75); anti-aliasing blends it with white, so match a
    // strong red channel against weak green and blue ones.
    let is_curve = |p: &image::Rgb<u8>| p.0[0] > 150 && p.0[1] < 120 && p.0[2] < 160;
    let mut stray = 0;
    for yy in (0..35).chain(h - 20..h) {
        for xx in 0..w {
            if is_curve(img.get_pixel(xx, yy)) {
                stray += 1;
            }
        }
    }
    assert_eq!(
        stray, 0,
        "curve pixels outside the panel: measured {stray}, expected 0"
    );
    let inside = img.pixels().filter(|p| is_curve(p)).count();
    assert!(
        inside > 1000,
        "curve pixels inside: measured {inside}, expected > 1000"
    );
}

/// A long noisy curve with sparse spikes (far more points than pixel columns), a short one and
/// a second long one on another time base, as a run's strain and drill groups give.
fn long_curves() -> [(Vec<f64>, Vec<f64>); 3] {
    let t: Vec<f64> = (0..300_000).map(|k| k as f64 * 1e-6).collect();
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let spike = if k % 7919 == 0 { -3.0 } else { 0.0 };
            (2e3 * t).sin() + 0.1 * ((k * 7 % 13) as f64 - 6.0) / 6.0 + spike
        })
        .collect();
    let ts: Vec<f64> = (0..50).map(|k| k as f64 * 6e-3).collect();
    let ys: Vec<f64> = ts.iter().map(|&t| t * t).collect();
    let td: Vec<f64> = (0..30_001).map(|k| 1e-5 * k as f64).collect();
    let yd: Vec<f64> = td.iter().map(|&t| (50.0 * t).cos()).collect();
    [(t, y), (ts, ys), (td, yd)]
}

#[test]
fn a_streamed_plot_is_the_plot_of_the_whole_data_pixel_for_pixel() {
    use tophammer::plot::{line_plot_streamed, StreamedPanel, StreamedSeries};
    let curves = long_curves();
    let labels = ["strain", "short", "drill"];
    let whole = out("streamed_whole.png");
    let series = |k: usize| Series {
        label: labels[k],
        x: &curves[k].0,
        y: &curves[k].1,
    };
    let panels = vec![
        Panel {
            y_label: "y [-]".into(),
            series: vec![series(0), series(1)],
        },
        Panel {
            y_label: "d [-]".into(),
            series: vec![series(2)],
        },
    ];
    line_plot(&whole, &Figure::new("streamed", "t [s]", panels)).unwrap();
    let streamed_series = |k: usize| {
        let (x, y) = (&curves[k].0, &curves[k].1);
        StreamedSeries {
            label: labels[k].to_string(),
            points: Box::new(move |f| {
                x.iter().zip(y).for_each(|(&a, &b)| f(a, b));
                Ok(())
            }),
        }
    };
    let streamed = out("streamed_stream.png");
    line_plot_streamed(
        &streamed,
        "streamed",
        "t [s]",
        vec![
            StreamedPanel {
                y_label: "y [-]".into(),
                series: vec![streamed_series(0), streamed_series(1)],
            },
            StreamedPanel {
                y_label: "d [-]".into(),
                series: vec![streamed_series(2)],
            },
        ],
    )
    .unwrap();
    let (a, b) = (
        image::open(&whole).unwrap().to_rgb8(),
        image::open(&streamed).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert_eq!(
        differing, 0,
        "pixels differing between whole and streamed plot"
    );
}

#[test]
fn the_streaming_decimator_gives_the_min_max_of_every_pixel_column() {
    use tophammer::plot::MinMaxDecimator;
    let [(t, y), (ts, ys), _] = long_curves();
    for (x, y, columns) in [
        (&t, &y, 1086),
        (&t, &y, 7),
        (&ts, &ys, 1086), // short: returned whole
        (&ts, &ys, 3),
    ] {
        let (lo, hi) = (x[0], x[x.len() - 1]);
        let mut d = MinMaxDecimator::new(lo, hi, columns);
        x.iter().zip(y.iter()).for_each(|(&a, &b)| d.push(a, b));
        let got = d.finish();
        let want = reference_decimation(x, y, lo, hi, columns);
        assert_eq!(got.len(), want.len(), "{columns} columns: point count");
        assert!(
            got.iter()
                .zip(&want)
                .all(|(g, w)| g.0.to_bits() == w.0.to_bits() && g.1.to_bits() == w.1.to_bits()),
            "{columns} columns: same points"
        );
    }
}

/// Per column of `[lo, hi]`, the first point of smallest and the first of largest y, in their
/// order; the whole curve when it has at most two points per column.
fn reference_decimation(x: &[f64], y: &[f64], lo: f64, hi: f64, columns: usize) -> Vec<(f64, f64)> {
    if x.len() <= 2 * columns {
        return x.iter().copied().zip(y.iter().copied()).collect();
    }
    let col = |v: f64| (((v - lo) * columns as f64 / (hi - lo)).floor() as usize).min(columns - 1);
    let mut out = Vec::new();
    let mut start = 0;
    while start < x.len() {
        let c = col(x[start]);
        let end = (start..x.len())
            .find(|&i| col(x[i]) != c)
            .unwrap_or(x.len());
        let (mut i_lo, mut i_hi) = (start, start);
        for i in start..end {
            if y[i] < y[i_lo] {
                i_lo = i;
            }
            if y[i] > y[i_hi] {
                i_hi = i;
            }
        }
        let mut idx = vec![i_lo, i_hi];
        idx.sort();
        idx.dedup();
        out.extend(idx.into_iter().map(|i| (x[i], y[i])));
        start = end;
    }
    out
}
