//! Command-line definitions. The flag names are a contract: tools and tests call them.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Caustica: a photon-mapping renderer for Mitsuba scenes.
#[derive(Parser, Debug)]
#[command(name = "caustica", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a Mitsuba XML scene to an image.
    Render(RenderArgs),
    /// Compare two images (EXR or PFM): RMSE, relative MSE, MAE, mean ratio.
    Compare(CompareArgs),
    /// Describe what a scene contains and what would not render.
    Info(InfoArgs),
    /// Render with several integrators for a time each, recording the error against a
    /// reference as the image converges, and plot error against time.
    Converge(ConvergeArgs),
}

#[derive(Args, Debug)]
pub struct ConvergeArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The reference image (EXR or PFM; an integer multiple of the render's size is
    /// block-averaged down).
    #[arg(long = "ref", value_name = "REF.exr")]
    pub reference: PathBuf,
    /// Seconds each integrator renders for.
    #[arg(long, value_parser = parse_seconds)]
    pub time: f64,
    /// Also stop each integrator at this many samples per pixel (iterations for sppm),
    /// whichever comes first: a curve that depends only on the seed, not on the machine.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Integrators to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "path,sppm,photonmapper")]
    pub integrators: Vec<String>,
    /// Image size: W (keeps the scene's aspect ratio) or WxH.
    #[arg(long, value_parser = parse_resolution)]
    pub res: Option<(u32, Option<u32>)>,
    /// Set a scene parameter (`$name` in the file), as NAME=VALUE. Repeatable.
    #[arg(short = 'D', value_parser = parse_define, action = clap::ArgAction::Append)]
    pub define: Vec<(String, String)>,
    /// Override the scene's pixel reconstruction filter (the shared references use box).
    #[arg(long, value_parser = ["box", "tent", "gaussian"])]
    pub rfilter: Option<String>,
    /// Record the error at most every SECONDS (default: after every pass).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub interval: Option<f64>,
    /// Random seed (default: the scene's sampler seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// The error-versus-time plot (PNG, log-log axes).
    #[arg(long, value_name = "OUT.png")]
    pub plot: PathBuf,
    /// The plot's title (default: the scene file's name and the image size).
    #[arg(long)]
    pub title: Option<String>,
    /// Also write every recorded point as CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Output image (.exr linear float, .pfm, or .png sRGB); default: the scene's name as .exr.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's sampler).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Image size: W (keeps the scene's aspect ratio) or WxH.
    #[arg(long, value_parser = parse_resolution)]
    pub res: Option<(u32, Option<u32>)>,
    /// Set a scene parameter (`$name` in the file), as NAME=VALUE. Repeatable.
    #[arg(short = 'D', value_parser = parse_define, action = clap::ArgAction::Append)]
    pub define: Vec<(String, String)>,
    /// Use this integrator instead of the scene's, keeping the parameters it understands.
    #[arg(long, value_parser = ["path", "direct", "volpath", "volpathmis", "ptracer", "photonmapper", "sppm", "bdpt", "vcm"])]
    pub integrator: Option<String>,
    /// Set an integrator parameter, as NAME=VALUE (checked as in the scene file). Repeatable.
    #[arg(long = "param", value_parser = parse_param, action = clap::ArgAction::Append)]
    pub params: Vec<(String, String)>,
    /// Random seed (default: the scene's sampler seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Render for this many seconds, refining until then (with --spp too: whichever comes
    /// first), and save the image.
    #[arg(long, allow_negative_numbers = true)]
    pub time: Option<f64>,
    /// Override the scene's pixel reconstruction filter.
    #[arg(long, value_parser = ["box", "tent", "gaussian"])]
    pub rfilter: Option<String>,
    /// Turn unsupported plugins and parameters into warnings and render anyway.
    #[arg(long)]
    pub lenient: bool,
    /// Spectral transport: each camera path carries three wavelengths (hero-wavelength
    /// sampling), colours become smooth spectra and dispersive glass splits white light (as a
    /// scene's own <boolean name="spectral" value="true"/> asks). Every integrator but the
    /// photon mapper's one-shot mode.
    #[arg(long)]
    pub spectral: bool,
    /// Refuse to start when the render would need more memory than this (e.g. 4G, 512M).
    #[arg(long, value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
    /// Extra outputs: comma-separated list of albedo and normal (denoising guides, from every
    /// integrator) and the photon mapper's direct, caustic, indirect, photons.
    #[arg(long, value_delimiter = ',')]
    pub aov: Vec<String>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// At the end, print one JSON line on standard output with the render's figures (time,
    /// samples, photons, rays/s, peak memory, output path, interrupted), for scripts.
    #[arg(long)]
    pub json: bool,
    /// Rewrite the output file (atomically) with the image so far at most every SECONDS, so
    /// that a long render can be looked at while it runs, and beside it the render's state
    /// (OUT.state, for -o OUT), from which --resume continues it.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub checkpoint: Option<f64>,
    /// Continue the render whose state a --checkpoint wrote (OUT.state): the same scene,
    /// integrator, parameters and seed (refused otherwise), with the budget the whole
    /// render's. With the same budget the image is the uninterrupted render's, bit for bit.
    #[arg(long, value_name = "STATE")]
    pub resume: Option<PathBuf>,
    /// Stream the image as it converges to the tev viewer listening at HOST:PORT (tev's
    /// default is 127.0.0.1:14158), every few seconds and at the end.
    #[arg(long, value_name = "HOST:PORT")]
    pub display_server: Option<String>,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The image under test.
    pub test: PathBuf,
    /// The reference image.
    pub reference: PathBuf,
    /// Average N×N blocks before comparing (reduces noise).
    #[arg(long, value_name = "N")]
    pub downsample: Option<u32>,
    /// Compare only the pixel rectangle x0,y0,x1,y1 (exclusive upper bounds).
    #[arg(long, value_parser = parse_crop)]
    pub crop: Option<(u32, u32, u32, u32)>,
    /// Write a false-colour map of the per-pixel relative error.
    #[arg(long, value_name = "OUT.png")]
    pub heatmap: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Set a scene parameter, as NAME=VALUE. Repeatable.
    #[arg(short = 'D', value_parser = parse_define, action = clap::ArgAction::Append)]
    pub define: Vec<(String, String)>,
}

pub fn parse_resolution(s: &str) -> Result<(u32, Option<u32>), String> {
    let parse = |t: &str| -> Result<u32, String> {
        let v: u32 = t.trim().parse().map_err(|_| format!("'{t}' is not a pixel count"))?;
        if v == 0 { Err("the resolution must be at least 1 pixel".into()) } else { Ok(v) }
    };
    match s.split_once(['x', 'X']) {
        Some((w, h)) => Ok((parse(w)?, Some(parse(h)?))),
        None => Ok((parse(s)?, None)),
    }
}

fn parse_define(s: &str) -> Result<(String, String), String> {
    let (k, v) = s.split_once('=').ok_or_else(|| format!("'{s}' is not NAME=VALUE"))?;
    if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!("'{k}' is not a parameter name (letters, digits and _)"));
    }
    Ok((k.to_string(), v.to_string()))
}

fn parse_param(s: &str) -> Result<(String, String), String> {
    let (k, v) = s.split_once('=').ok_or_else(|| format!("'{s}' is not NAME=VALUE"))?;
    if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!("'{k}' is not a parameter name (letters, digits and _)"));
    }
    Ok((k.to_string(), v.to_string()))
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number of seconds"))?;
    if v.is_nan() || v <= 0.0 || v.is_infinite() {
        return Err(format!("the time budget must be a positive number of seconds, not '{s}'"));
    }
    Ok(v)
}

fn parse_crop(s: &str) -> Result<(u32, u32, u32, u32), String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|t| t.trim().parse::<u32>().map_err(|_| format!("'{t}' is not a pixel coordinate")))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [a, b, c, d] if c > a && d > b => Ok((*a, *b, *c, *d)),
        [_, _, _, _] => Err("the crop needs x1 > x0 and y1 > y0".into()),
        _ => Err("the crop is x0,y0,x1,y1".into()),
    }
}

fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.chars().last() {
        Some('k' | 'K') => (&t[..t.len() - 1], 1u64 << 10),
        Some('m' | 'M') => (&t[..t.len() - 1], 1 << 20),
        Some('g' | 'G') => (&t[..t.len() - 1], 1 << 30),
        Some('t' | 'T') => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    let v: f64 = num.trim().parse().map_err(|_| format!("'{s}' is not a size like 4G or 512M"))?;
    if v.is_nan() || v <= 0.0 || !v.is_finite() {
        return Err(format!("'{s}' is not a positive size"));
    }
    Ok((v * mult as f64) as u64)
}
