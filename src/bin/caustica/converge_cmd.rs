//! `caustica converge SCENE --ref REF --time T --integrators a,b,c --plot OUT.png [--csv]`:
//! error against time, the figure every rendering paper shows.
//!
//! Each integrator renders the scene for `T` seconds with a time budget (or until `--spp`
//! samples per pixel, whichever comes first); after its passes
//! (every pass, or at most every `--interval` seconds) the image so far is compared with the
//! reference. The error is the relative MSE `mean((a−b)²/(b²+0.01))` of
//! `caustica compare`/`compare.py`, on 4×4-pixel block averages of both images (as the shared
//! scenes' README reports it: per-pixel noise of a long reference would otherwise set a
//! floor the curves flatten on); the CSV also has the full-resolution figure. Measuring costs a
//! develop and a compare per recorded pass, counted in the integrator's time.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::Ordering;
use std::time::Duration;

use caustica::compare::{block_average, compare, match_sizes};
use caustica::film::Film;
use caustica::image_io::{Image, read_image};
use caustica::render::{PassStatus, RenderControl, Stage};
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

use crate::cli::ConvergeArgs;
use crate::progress::{Interrupt, Progress};
use crate::render_cmd::{Failure, filter_by_name};

/// Block size of the plotted error.
pub const BLOCK: u32 = 4;

/// One recorded point of one integrator's curve.
#[derive(Clone, Debug)]
struct Point {
    integrator: String,
    /// Since the integrator's render began (photon tracing included).
    seconds: f64,
    samples: u32,
    unit: &'static str,
    passes: u32,
    /// Relative MSE at full resolution.
    relmse: f64,
    /// Relative MSE of [`BLOCK`]² block averages.
    relmse_blocks: f64,
}

/// Relative MSE of `image` against `reference` at full resolution and on [`BLOCK`]² blocks.
fn errors(image: Image, reference: &Image) -> Result<(f64, f64), String> {
    let (a, b) = match_sizes(image, reference.clone())?;
    let full = compare(&a, &b)?.relmse;
    let blocks = compare(&block_average(&a, BLOCK), &block_average(&b, BLOCK))?.relmse;
    Ok((full, blocks))
}

/// Records points from `pass_finished`, passing progress and Ctrl-C through.
struct Recorder<'a> {
    progress: &'a Progress,
    reference: &'a Image,
    integrator: String,
    interval: Option<Duration>,
    points: Mutex<Vec<Point>>,
    error: Mutex<Option<String>>,
}

impl Recorder<'_> {
    fn record(&self, image: Image, samples: u32, unit: &'static str, passes: u32, elapsed: Duration) {
        match errors(image, self.reference) {
            Ok((relmse, relmse_blocks)) => {
                if let Ok(mut p) = self.points.lock() {
                    p.push(Point {
                        integrator: self.integrator.clone(),
                        seconds: elapsed.as_secs_f64(),
                        samples,
                        unit,
                        passes,
                        relmse,
                        relmse_blocks,
                    });
                }
            }
            Err(e) => {
                if let Ok(mut g) = self.error.lock() {
                    g.get_or_insert(e);
                }
            }
        }
    }
}

impl RenderControl for Recorder<'_> {
    fn progress(&self, stage: Stage, done: u64, total: u64) {
        self.progress.progress(stage, done, total)
    }

    fn cancelled(&self) -> bool {
        self.progress.cancelled() || self.error.lock().map(|g| g.is_some()).unwrap_or(true)
    }

    fn pass_finished(&self, film: &Film, status: &PassStatus) {
        let last = self.points.lock().ok().and_then(|p| p.last().map(|p| p.seconds));
        let due = match (self.interval, last) {
            (Some(iv), Some(t)) => status.elapsed.as_secs_f64() - t >= iv.as_secs_f64(),
            _ => true,
        };
        if due {
            let image = Image { width: film.width, height: film.height, pixels: film.develop(0) };
            self.record(image, status.samples, status.unit, status.passes, status.elapsed);
        }
    }
}

/// Runs `caustica converge`; returns false when Ctrl-C cut it short (what was recorded is still
/// written).
pub fn run(args: &ConvergeArgs, interrupt: &Interrupt) -> Result<bool, Failure> {
    let reference = read_image(&args.reference, false).map_err(|e| Failure::Message(e.to_string()))?;
    let opts = LoadOptions {
        params: args.define.clone(),
        resolution: args.res,
        filter: args.rfilter.as_deref().and_then(filter_by_name),
        ..Default::default()
    };
    let mut session = Session::load_file(&args.scene, &opts).map_err(Failure::Scene)?;
    let (w, h) = session.sensor().resolution();
    // refuse a reference of the wrong size before spending any time rendering
    errors(Image { width: w, height: h, pixels: vec![Default::default(); (w * h) as usize] }, &reference)
        .map_err(|e| Failure::Message(format!("--ref {}: {e}", args.reference.display())))?;
    // every integrator name and its parameters are checked before anything renders
    if args.integrators.is_empty() {
        return Err(Failure::Message("--integrators names no integrator".into()));
    }
    for name in &args.integrators {
        session.set_integrator(name).map_err(Failure::Scene)?;
    }
    let settings = RenderSettings::checked(args.spp, Some(args.time), args.seed, args.threads)?;
    let mut all = Vec::new();
    let mut interrupted = false;
    for name in &args.integrators {
        session.set_integrator(name).map_err(Failure::Scene)?;
        if !args.quiet {
            for w in session.warnings() {
                crate::report::print_warning(w);
            }
        }
        let progress = Progress::new(args.quiet, interrupt.requested.clone(), settings.budget.time);
        let rec = Recorder {
            progress: &progress,
            reference: &reference,
            integrator: name.clone(),
            interval: args.interval.map(Duration::from_secs_f64),
            points: Mutex::new(Vec::new()),
            error: Mutex::new(None),
        };
        let out = session.render(&settings, &rec);
        progress.finish();
        if let Some(e) = rec.error.lock().ok().and_then(|mut g| g.take()) {
            return Err(Failure::Message(e));
        }
        // the render's final state is always a point, even between intervals
        let recorded = rec.points.lock().map(|p| p.last().map(|p| p.samples)).unwrap_or(None);
        if out.samples > 0 && recorded != Some(out.samples) {
            rec.record(out.image(), out.samples, out.unit, out.passes, out.elapsed);
        }
        let points = rec.points.into_inner().unwrap_or_default();
        if !args.quiet {
            if let Some(p) = points.last() {
                say!(
                    "{name}: {} points, last at {:.2} s ({} {}): relMSE {:.6}, on {BLOCK}×{BLOCK} blocks {:.6}",
                    points.len(),
                    p.seconds,
                    p.samples,
                    p.unit,
                    p.relmse,
                    p.relmse_blocks
                );
            }
        }
        all.extend(points);
        if interrupt.requested.load(Ordering::SeqCst) || out.interrupted {
            interrupted = true;
            break;
        }
    }
    if let Some(csv) = &args.csv {
        write_csv(csv, &all).map_err(Failure::Message)?;
    }
    let scene_name = args.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let title = match &args.title {
        Some(t) => t.clone(),
        None => format!("{scene_name}, {w}×{h}: error against time"),
    };
    plot(&args.plot, &title, &args.integrators, &all).map_err(Failure::Message)?;
    if !args.quiet {
        let csv = args.csv.as_ref().map(|c| format!(" and {}", c.display())).unwrap_or_default();
        say!("wrote {}{csv}", args.plot.display());
    }
    Ok(!interrupted)
}

/// Writes `path` through a temporary file and a rename, as images are.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write '{}': {e}", path.display())
    })
}

fn write_csv(path: &Path, points: &[Point]) -> Result<(), String> {
    let mut s = String::from("integrator,seconds,samples,unit,passes,relmse,relmse_4x4\n");
    for p in points {
        s.push_str(&format!(
            "{},{:.4},{},{},{},{:.8e},{:.8e}\n",
            p.integrator, p.seconds, p.samples, p.unit, p.passes, p.relmse, p.relmse_blocks
        ));
    }
    write_atomic(path, s.as_bytes())
}

/// Colours of the curves, in the order of `--integrators` (colour-blind safe: Okabe and Ito).
const COLOURS: [(u8, u8, u8); 6] =
    [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (230, 159, 0), (86, 180, 233)];

/// Draws the curves on log-log axes into a PNG (800×560; labels in the embedded DejaVu Sans).
fn plot(path: &Path, title: &str, order: &[String], points: &[Point]) -> Result<(), String> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| format!("cannot draw the plot: {e}");
    // labels need a font; registering the embedded one avoids any system font lookup
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    let usable: Vec<&Point> =
        points.iter().filter(|p| p.seconds > 0.0 && p.relmse_blocks > 0.0 && p.relmse_blocks.is_finite()).collect();
    if usable.is_empty() {
        return Err("no points to plot (no pass finished, or every error was zero)".into());
    }
    let (mut t0, mut t1, mut e0, mut e1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in &usable {
        t0 = t0.min(p.seconds);
        t1 = t1.max(p.seconds);
        e0 = e0.min(p.relmse_blocks);
        e1 = e1.max(p.relmse_blocks);
    }
    // a little room around the data (and below it for the legend), and ranges never empty
    let (t0, t1) = (t0 / 1.3, (t1 * 1.3).max(t0 * 2.0));
    let (e0, e1) = (e0 / 4.0, (e1 * 1.5).max(e0 * 3.0));
    let (w, h) = (800u32, 560u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(18)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(format!("relative MSE ({BLOCK}×{BLOCK} blocks)"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .x_label_formatter(&|v| {
                // 0.001, 0.01, 0.1, 1, 10: as many decimals as the tick needs
                let s = format!("{v:.3}");
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            })
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, name) in order.iter().enumerate() {
            let pts: Vec<(f64, f64)> =
                usable.iter().filter(|p| &p.integrator == name).map(|p| (p.seconds, p.relmse_blocks)).collect();
            if pts.is_empty() {
                continue;
            }
            let (r, g, b) = COLOURS[i % COLOURS.len()];
            let colour = RGBColor(r, g, b);
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))).map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 17))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or("plot buffer of the wrong size")?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| err(&e))?;
    write_atomic(path, &png)
}
