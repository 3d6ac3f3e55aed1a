//! Sensor plugins (`perspective`, `thinlens`, `orthographic`) with their film (`hdrfilm`, `ldrfilm`),
//! reconstruction filter and sampler.

use super::Builder;
use crate::film::Filter;
use crate::image_io::PixelFormat;
use crate::sampler::SamplerKind;
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode};
use crate::scene::props::Props;
use std::sync::Arc;

use crate::sensor::{Camera, FovAxis, RollingShutter, Sensor, Shutter};

pub(super) const SUPPORTED_SENSORS: &str = "perspective, thinlens, orthographic";
pub(super) const SUPPORTED_FILMS: &str = "hdrfilm, ldrfilm";
pub(super) const SUPPORTED_FILTERS: &str = "box, tent, gaussian, mitchell, catmullrom, lanczos";
pub(super) const SUPPORTED_SAMPLERS: &str =
    "independent, stratified, multijitter, orthogonal, ldsampler, halton, hammersley, sobol";

/// Largest image side accepted before the memory check.
pub const MAX_RESOLUTION: i64 = 1 << 20;

struct FilmSettings {
    width: u32,
    height: u32,
    filter: Filter,
    /// Crop window: offset and size, within `width × height`.
    crop: Option<((u32, u32), (u32, u32))>,
    pixel_format: PixelFormat,
}

fn build_filter(b: &mut Builder, o: &ObjectNode) -> SceneResult<Filter> {
    let p = Props::new(o);
    let f = match o.plugin.as_str() {
        "box" => Filter::Box,
        "tent" => Filter::Tent { radius: p.float_checked("radius", 1.0, "positive", |r| r > 0.0 && r <= 16.0)? },
        "gaussian" => Filter::Gaussian { stddev: p.float_checked("stddev", 0.5, "positive", |s| s > 0.0 && s <= 4.0)? },
        "mitchell" => Filter::Mitchell { b: p.float("b", 1.0 / 3.0)?, c: p.float("c", 1.0 / 3.0)? },
        "catmullrom" => Filter::Mitchell { b: 0.0, c: 0.5 },
        "lanczos" => Filter::Lanczos { lobes: p.int_in("lobes", 3, 1..=8)? as u32 },
        _ => {
            b.unsupported(o, SUPPORTED_FILTERS, None)?;
            Filter::Box
        }
    };
    b.finish_props(&p)?;
    Ok(f)
}

fn build_film<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<FilmSettings> {
    let p = Props::new(o);
    let children = b.children(o)?;
    if o.plugin != "hdrfilm" && o.plugin != "ldrfilm" {
        b.unsupported(o, SUPPORTED_FILMS, None)?;
    }
    let width = p.int_in("width", 768, 1..=MAX_RESOLUTION)? as u32;
    let height = p.int_in("height", 576, 1..=MAX_RESOLUTION)? as u32;
    let pixel_format = film_pixel_format(b, &p)?;
    // Encoding hints: the output file's extension decides the file format, and samples are
    // written as 32-bit floats (EXR, PFM) or 8-bit sRGB (PNG).
    for hint in ["file_format", "component_format"] {
        let _ = p.string_opt(hint)?;
    }
    let _ = p.bool("sample_border", false)?;
    let _ = p.bool("banner", false)?;
    // Mitsuba 0.6: the output's name (the command line names it here), a log attached to
    // the output, edge handling that sample_border replaced, Reinhard parameters
    let _ = p.string_opt("filename")?;
    let _ = p.bool("attach_log", false)?;
    let _ = p.bool("high_quality_edges", false)?;
    for name in ["key", "burn"] {
        if let Some((_, loc)) = p.float_opt(name)? {
            b.warn(
                Some(loc),
                format!("film '{name}' (Reinhard tone mapping) is not applied: PNG output uses the sRGB curve"),
            );
        }
    }
    if let Some((t, loc)) = p.string_opt("tonemap_method")? {
        if t != "gamma" {
            b.warn(Some(loc), format!("tonemap_method '{t}' is not applied: PNG output uses the sRGB curve"));
        }
    }
    for (name, neutral) in [("exposure", 0.0f32), ("gamma", -1.0)] {
        if let Some((v, loc)) = p.float_opt(name)? {
            if v != neutral && !(name == "gamma" && (v - 2.2).abs() < 0.01) {
                b.warn(Some(loc), format!("film '{name}' = {v} is not applied to the output"));
            }
        }
    }
    // Mitsuba's crop window: the image produced is the window, the projection the full frame's
    let ox = p.int_in("crop_offset_x", 0, 0..=width as i64 - 1)? as u32;
    let oy = p.int_in("crop_offset_y", 0, 0..=height as i64 - 1)? as u32;
    let cw = p.int_in("crop_width", (width - ox) as i64, 1..=(width - ox) as i64)? as u32;
    let ch = p.int_in("crop_height", (height - oy) as i64, 1..=(height - oy) as i64)? as u32;
    let crop = ((ox, oy), (cw, ch));
    let crop = (crop != ((0, 0), (width, height))).then_some(crop);
    let filters = children.take_class(ObjectClass::RFilter);
    let filter = match filters.as_slice() {
        [] => Filter::Gaussian { stddev: 0.5 },
        [f] => build_filter(b, f.node)?,
        [_, f, ..] => {
            return Err(SceneError::at(ErrorKind::InvalidValue, f.loc, "a film can have only one <rfilter>"));
        }
    };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(FilmSettings { width, height, filter, crop, pixel_format })
}

/// The film's `pixel_format` (Mitsuba 3's names and Mitsuba 0.6's): linear sRGB, XYZ or
/// luminance. The alpha variants write the colour without alpha, with a warning (no
/// integrator reports coverage); 0.6's spectral bins are refused.
fn film_pixel_format(b: &mut Builder, p: &Props) -> SceneResult<PixelFormat> {
    let Some((name, loc)) = p.string_opt("pixel_format")? else { return Ok(PixelFormat::Rgb) };
    let (format, alpha) = match name.to_ascii_lowercase().as_str() {
        "rgb" => (PixelFormat::Rgb, false),
        "rgba" => (PixelFormat::Rgb, true),
        "xyz" => (PixelFormat::Xyz, false),
        "xyza" => (PixelFormat::Xyz, true),
        "luminance" | "y" => (PixelFormat::Luminance, false),
        "luminance_alpha" | "luminancealpha" | "ya" => (PixelFormat::Luminance, true),
        _ => {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                loc,
                format!("pixel_format '{name}' is not one Caustica writes"),
            )
            .with_hint("use rgb, xyz or luminance (or their alpha variants, written without alpha)"));
        }
    };
    if alpha {
        b.warn(
            Some(loc),
            format!("pixel_format '{name}': the image is written without its alpha channel (no coverage is recorded)"),
        );
    }
    Ok(format)
}

fn build_sampler(b: &mut Builder, o: &ObjectNode) -> SceneResult<(SamplerKind, u32, u64)> {
    let p = Props::new(o);
    let kind = match o.plugin.as_str() {
        "independent" => SamplerKind::Independent,
        "stratified" | "multijitter" | "orthogonal" | "ldsampler" | "halton" | "hammersley" | "sobol"
        | "low_discrepancy" => {
            // options of the other samplers that change nothing for a padded Sobol sequence
            let _ = p.bool("jitter", true)?;
            let _ = p.int_opt("strength")?;
            let _ = p.bool("scramble", true)?;
            let _ = p.int_opt("dimension")?;
            SamplerKind::Sobol
        }
        _ => {
            b.unsupported(o, SUPPORTED_SAMPLERS, None)?;
            SamplerKind::Independent
        }
    };
    let spp = p.int_in("sample_count", 4, 1..=(1 << 24))? as u32;
    let seed = p.int_in("seed", 0, 0..=i64::MAX)? as u64;
    b.finish_props(&p)?;
    Ok((kind, spp, seed))
}

/// The diagonal field of view of a focal length like "50mm" in 35 mm-film terms, as Mitsuba 3
/// defines it: measured across the diagonal of a 36 × 24 mm frame.
pub(super) fn diagonal_fov_from_focal_length(s: &str) -> Option<f32> {
    let mm: f32 = s.trim().trim_end_matches("mm").trim().parse().ok()?;
    let diagonal = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
    (mm > 0.0 && mm.is_finite()).then(|| (2.0 * (diagonal / (2.0 * mm)).atan()).to_degrees())
}

pub(super) fn build_sensor<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Sensor> {
    let p = Props::new(o);
    let children = b.children(o)?;
    if !matches!(o.plugin.as_str(), "perspective" | "thinlens" | "orthographic") {
        let hint = (o.plugin == "telecentric").then_some("use an orthographic camera");
        b.unsupported(o, SUPPORTED_SENSORS, hint)?;
    }
    let medium = b.surrounding_medium(&children)?;
    let films = children.take_class(ObjectClass::Film);
    let film = match films.as_slice() {
        [] => FilmSettings {
            width: 768,
            height: 576,
            filter: Filter::Gaussian { stddev: 0.5 },
            crop: None,
            pixel_format: PixelFormat::Rgb,
        },
        [f] => build_film(b, f.node)?,
        [_, f, ..] => {
            return Err(SceneError::at(ErrorKind::InvalidValue, f.loc, "a sensor can have only one <film>"));
        }
    };
    let mut film = film;
    if let Some((w, h)) = b.opts.resolution {
        let h = h.unwrap_or_else(|| ((w as f64 * film.height as f64 / film.width as f64).round() as u32).max(1));
        // a crop window keeps its place in the frame
        if let Some(((ox, oy), (cw, ch))) = film.crop {
            let (fx, fy) = (w as f64 / film.width as f64, h as f64 / film.height as f64);
            let ox = ((ox as f64 * fx) as u32).min(w - 1);
            let oy = ((oy as f64 * fy) as u32).min(h - 1);
            let cw = ((cw as f64 * fx).round() as u32).clamp(1, w - ox);
            let ch = ((ch as f64 * fy).round() as u32).clamp(1, h - oy);
            film.crop = Some(((ox, oy), (cw, ch)));
        }
        film.width = w;
        film.height = h;
    }
    if let Some(f) = b.opts.filter {
        film.filter = f;
    }
    let samplers = children.take_class(ObjectClass::Sampler);
    let (kind, spp, seed) = match samplers.as_slice() {
        [] => (SamplerKind::Independent, 4, 0),
        [s] => build_sampler(b, s.node)?,
        [_, s, ..] => {
            return Err(SceneError::at(ErrorKind::InvalidValue, s.loc, "a sensor can have only one <sampler>"));
        }
    };
    let sensor = |camera: Camera| Sensor {
        camera,
        filter: film.filter,
        spp,
        sampler: kind,
        seed,
        medium,
        motion_blur: false,
        instant: None,
        pixel_format: film.pixel_format,
    };
    let near = |p: &Props| p.float_checked("near_clip", 1e-2, "positive", |v| v > 0.0);
    if o.plugin == "orthographic" {
        let near = near(&p)?;
        let far = p.float_checked("far_clip", 1e4, "greater than near_clip", |v| v > near)?;
        let (to_world, motion) = p.motion_opt("to_world")?.unwrap_or_default();
        let mut camera = Camera::orthographic(film.width, film.height, to_world, near, far);
        if let Some((offset, size)) = film.crop {
            camera.crop(offset, size);
        }
        camera.motion = motion.map(Arc::new);
        camera.shutter = shutter(&p)?;
        b.finish_children(&children)?;
        b.finish_props(&p)?;
        return Ok(sensor(camera));
    }
    // Mitsuba 3: `fov` along `fov_axis`, or else `focal_length` (default 50 mm) across the
    // image diagonal, in which case `fov_axis` is not read
    let (fov, fov_loc, axis) = match p.float_opt("fov")? {
        Some((f, loc)) => {
            let axis = match p.choice("fov_axis", "x", &["x", "y", "diagonal", "smaller", "larger"])? {
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => FovAxis::X,
            };
            (f, loc.clone(), axis)
        }
        None => {
            if let Some(axis) = p.get("fov_axis") {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &axis.loc,
                    "'fov_axis' applies only to 'fov': a focal length (by default 50 mm) is measured across the image diagonal",
                )
                .with_hint("give the field of view with 'fov', or remove 'fov_axis'"));
            }
            let (text, loc) = match p.string_opt("focal_length")? {
                Some((s, loc)) => (s, loc.clone()),
                None => ("50mm", o.loc.clone()),
            };
            let fov = diagonal_fov_from_focal_length(text).ok_or_else(|| {
                SceneError::at(ErrorKind::InvalidValue, &loc, format!("'{text}' is not a focal length like \"50mm\""))
            })?;
            (fov, loc, FovAxis::Diagonal)
        }
    };
    if !(fov > 0.0 && fov < 180.0) {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &fov_loc,
            format!("the field of view must be between 0 and 180 degrees, but is {fov}"),
        ));
    }
    let near = near(&p)?;
    let far = p.float_checked("far_clip", 1e4, "greater than near_clip", |v| v > near)?;
    let (to_world, motion) = p.motion_opt("to_world")?.unwrap_or_default();
    let mut camera = Camera::new(fov, axis, film.width, film.height, to_world, near, far);
    camera.motion = motion.map(Arc::new);
    if let Some((offset, size)) = film.crop {
        camera.crop(offset, size);
    }
    let focus = p.float_checked("focus_distance", far, "positive", |v| v > 0.0)?;
    if o.plugin == "thinlens" {
        camera.aperture_radius = p.float_checked("aperture_radius", 0.0, "non-negative", |v| v >= 0.0)?;
        camera.focus_distance = focus;
    }
    for name in ["principal_point_offset_x", "principal_point_offset_y"] {
        if let Some((v, loc)) = p.float_opt(name)? {
            if v != 0.0 {
                return Err(SceneError::at(
                    ErrorKind::Unsupported,
                    loc,
                    format!("'{name}' (an off-centre principal point) is not supported"),
                ));
            }
        }
    }
    camera.shutter = shutter(&p)?;
    // an older spelling of the interval's length, which `shutter_close` gives
    let _ = p.float("shutter_open_time", 0.0)?;
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(sensor(camera))
}

/// The sensor's shutter: `shutter_open` and `shutter_close` (both 0 by default, as in Mitsuba
/// 3), and a rolling shutter by `rolling_shutter_type` and `rolling_shutter_duration`.
fn shutter(p: &Props) -> SceneResult<Shutter> {
    let open = p.float("shutter_open", 0.0)?;
    let close = p.float_checked("shutter_close", open, "at least shutter_open", |v| v >= open)?;
    let kind = p.choice("rolling_shutter_type", "none", &RollingShutter::NAMES)?;
    let rolling = RollingShutter::from_name(kind).unwrap_or(RollingShutter::Global);
    let line_exposure = p.float_checked(
        "rolling_shutter_duration",
        0.0,
        "between 0 and the shutter interval (shutter_close - shutter_open)",
        |v| v >= 0.0 && v <= close - open,
    )?;
    if rolling != RollingShutter::Global && close > open && !(line_exposure > 0.0) {
        // lines exposed for no time: camera paths could still sample them, but light paths
        // and photon passes would reach none
        let loc = p.get("rolling_shutter_duration").map(|q| &q.loc).or(p.get("rolling_shutter_type").map(|q| &q.loc));
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            loc.unwrap_or(p.loc()),
            "a rolling shutter needs 'rolling_shutter_duration' above 0: how long each line is exposed",
        )
        .with_hint("give a duration up to the shutter interval (shutter_close - shutter_open)"));
    }
    Ok(Shutter { open, close, rolling, line_exposure })
}
