//! `caustica render` and the no-argument built-in render.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use caustica::film::Filter;
use caustica::image_io::{PixelFormat, check_format, check_writable};
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

use crate::cli::RenderArgs;
use crate::live::Live;
use crate::progress::{Interrupt, Progress};
use crate::report;

/// Why a command failed.
pub enum Failure {
    Scene(caustica::scene::SceneError),
    Message(String),
}

impl From<String> for Failure {
    fn from(s: String) -> Self {
        Failure::Message(s)
    }
}

/// The scene `caustica` renders without arguments.
pub use caustica::BUILTIN_SCENE;

/// The filter `--rfilter NAME` stands for.
pub fn filter_by_name(name: &str) -> Option<Filter> {
    match name {
        "box" => Some(Filter::Box),
        "tent" => Some(Filter::Tent { radius: 1.0 }),
        "gaussian" => Some(Filter::Gaussian { stddev: 0.5 }),
        _ => None,
    }
}

fn load_options(args: &RenderArgs) -> LoadOptions {
    LoadOptions {
        params: args.define.clone(),
        lenient: args.lenient,
        integrator: args.integrator.clone(),
        integrator_params: args.params.clone(),
        resolution: args.res,
        filter: args.rfilter.as_deref().and_then(filter_by_name),
        max_memory: args.max_memory,
        file_root: None,
        spectral: args.spectral,
    }
}

fn human_count(x: u64) -> String {
    let x = x as f64;
    if x >= 1e9 {
        format!("{:.2} G", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

fn human_rate(x: f64) -> String {
    if x >= 1e9 {
        format!("{:.2} G", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} k", x / 1e3)
    } else {
        format!("{x:.0} ")
    }
}

/// Applies `--aov` to a loaded session (`--integrator` and `--param` were applied to the
/// integrator description when it was loaded).
fn configure(session: &mut Session, args: &RenderArgs) -> Result<(), Failure> {
    let aovs: Vec<&str> = args.aov.iter().map(|s| s.as_str()).collect();
    session.set_aovs(&aovs).map_err(|e| Failure::Message(format!("--aov: {e}")))?;
    Ok(())
}

/// Renders the built-in Cornell box to `caustica.png` in the current directory.
pub fn run_builtin(interrupt: &Interrupt) -> Result<bool, Failure> {
    let args = RenderArgs {
        scene: PathBuf::from("<built-in Cornell box>"),
        output: Some(PathBuf::from("caustica.png")),
        spp: None,
        res: None,
        define: Vec::new(),
        integrator: None,
        params: Vec::new(),
        seed: None,
        threads: None,
        time: None,
        rfilter: None,
        lenient: false,
        spectral: false,
        max_memory: None,
        aov: Vec::new(),
        quiet: false,
        json: false,
        checkpoint: None,
        resume: None,
        display_server: None,
    };
    say!("no scene given: rendering the built-in Cornell box (see `caustica --help` for more)");
    let output = Path::new("caustica.png");
    check_writable(output, PixelFormat::Rgb).map_err(|e| Failure::Message(e.to_string()))?;
    let settings = RenderSettings::checked(args.spp, args.time, args.seed, args.threads)?;
    let cwd = std::env::current_dir().map_err(|e| format!("cannot determine the current directory: {e}"))?;
    let session = Session::load_str(BUILTIN_SCENE, &cwd.join("builtin-cornell.xml"), &load_options(&args))
        .map_err(Failure::Scene)?;
    render_session(&args, &settings, session, output, interrupt)
}

/// `caustica render …`. Returns whether the render completed (false: interrupted).
pub fn run(args: &RenderArgs, interrupt: &Interrupt) -> Result<bool, Failure> {
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
        PathBuf::from(format!("{stem}.exr"))
    });
    // fail before any work if the output cannot be written or the settings are wrong; --time
    // alone replaces the scene's sample count, with --spp whichever comes first
    check_writable(&output, PixelFormat::Rgb).map_err(|e| Failure::Message(e.to_string()))?;
    let settings = RenderSettings::checked(args.spp, args.time, args.seed, args.threads)?;
    let t0 = Instant::now();
    let session = Session::load_file(&args.scene, &load_options(args)).map_err(Failure::Scene)?;
    if !args.quiet {
        say!("loaded {} in {:.2} s", args.scene.display(), t0.elapsed().as_secs_f64());
    }
    render_session(args, &settings, session, &output, interrupt)
}

fn render_session(
    args: &RenderArgs,
    settings: &RenderSettings,
    mut session: Session,
    output: &Path,
    interrupt: &Interrupt,
) -> Result<bool, Failure> {
    configure(&mut session, args)?;
    if !args.quiet {
        for w in session.warnings() {
            report::print_warning(w);
        }
    }
    let (w, h) = session.sensor().resolution();
    let pixel_format = session.sensor().pixel_format;
    // the output was checked before loading; now that the film is known, whether it can hold
    // the film's pixel format
    check_format(output, pixel_format).map_err(|e| Failure::Message(e.to_string()))?;
    crate::memory::check(&session, args.max_memory)?;
    let budget = settings.budget;
    let progress = Progress::new(args.quiet, interrupt.requested.clone(), budget.time);
    let checkpoint = args.checkpoint.map(|s| (Duration::from_secs_f64(s), output));
    let live = Live::new(&progress, session.integrator().layer_names(), checkpoint, pixel_format, args.quiet);
    if let Some(addr) = &args.display_server {
        live.connect_display(addr, &output.display().to_string(), (w, h));
    }
    let out = match &args.resume {
        None => session.render(settings, &live),
        Some(path) => {
            let bytes = std::fs::read(path).map_err(|e| format!("--resume {}: {e}", path.display()))?;
            let state = session.state_from_bytes(&bytes).map_err(|e| format!("--resume {}: {e}", path.display()))?;
            if !args.quiet {
                say!("resuming {} after its pass {}", path.display(), state.planner.passes);
            }
            session.resume(settings, state, &live).map_err(|e| format!("--resume {}: {e}", path.display()))?
        }
    };
    progress.finish();
    let interrupted = out.interrupted || interrupt.requested.load(Ordering::SeqCst);
    if out.samples == 0 {
        if interrupted {
            say!("interrupted before the first pass finished: no image was written");
            if args.json {
                report::print_stdout(&format!("{}\n", json_summary(&out, (w, h), None, true)));
            }
            return Ok(false);
        }
        return Err(Failure::Message("the render produced no samples".into()));
    }
    let image = out.image();
    let layers = out.aovs();
    crate::live::save(output, &image, pixel_format, &layers).map_err(Failure::Message)?;
    let mut shown = vec![&image];
    shown.extend(layers.iter().map(|(_, l)| l));
    live.display_now(&shown);
    if out.film.nonfinite_samples() > 0 {
        say!("warning: {} samples were NaN or infinite and were dropped", out.film.nonfinite_samples());
    }
    if !args.quiet {
        for n in &out.notes {
            say!("{n} (prepared in {:.2} s)", out.prepare_time.as_secs_f64());
        }
    }
    let secs = out.elapsed.as_secs_f64();
    let status = if interrupted { " (PARTIAL: interrupted)" } else { "" };
    if !args.quiet || interrupted {
        let photons = if out.photons > 0 { format!(", {} photons", human_count(out.photons)) } else { String::new() };
        say!(
            "{w}×{h}, {} {}{photons}, {secs:.2} s, {}rays/s{status} → {}",
            out.samples,
            out.unit,
            human_rate(out.rays as f64 / secs.max(1e-9)),
            output.display()
        );
    }
    if args.json {
        report::print_stdout(&format!("{}\n", json_summary(&out, (w, h), Some(output), interrupted)));
    }
    Ok(!interrupted)
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\r' => o.push_str("\\r"),
            '\t' => o.push_str("\\t"),
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// A finite number as JSON (non-finite numbers have no JSON form: null).
fn json_number(x: f64) -> String {
    if x.is_finite() { format!("{x}") } else { "null".into() }
}

/// The `--json` line: one object, keys fixed (scripts read them), numbers in SI units.
fn json_summary(
    out: &caustica::render::RenderOutput,
    (w, h): (u32, u32),
    output: Option<&Path>,
    interrupted: bool,
) -> String {
    let secs = out.elapsed.as_secs_f64();
    let rate = if secs > 0.0 { out.rays as f64 / secs } else { 0.0 };
    let peak = caustica::resources::peak_memory().map(|b| b.to_string()).unwrap_or_else(|| "null".into());
    let output = output.map(|p| json_string(&p.display().to_string())).unwrap_or_else(|| "null".into());
    format!(
        "{{\"width\":{w},\"height\":{h},\"time_s\":{},\"prepare_s\":{},\"samples\":{},\"unit\":{},\"passes\":{},\"photons\":{},\"rays\":{},\"rays_per_s\":{},\"photons_per_s\":{},\"cut_paths\":{},\"peak_memory_bytes\":{peak},\"output\":{output},\"interrupted\":{interrupted}}}",
        json_number(secs),
        json_number(out.prepare_time.as_secs_f64()),
        out.samples,
        json_string(out.unit),
        out.passes,
        out.photons,
        out.rays,
        json_number(rate.round()),
        json_number(if secs > 0.0 { (out.photons as f64 / secs).round() } else { 0.0 }),
        out.cut_paths,
    )
}
