//! Keyframed motion (Mitsuba's `<animation>`) and the shutter: a motion-blurred image is the
//! mean over the shutter of still images of the scene at each instant, for every integrator
//! that renders motion (the path tracer by a time per camera path, the light tracer by a time
//! per light path weighed by the line's exposure, the photon mapper and SPPM by one instant per
//! pass); bad animations are refused with their position.
//!
//! The still images are written with the interpolated placement spelled out as a plain
//! transform (translations and angles about a fixed axis interpolate linearly under the
//! decomposition [`caustica::math::Motion`] uses), so they are an independent reference of
//! the keyframes' meaning as well as of the time sampling.

mod common;

use caustica::image_io::Image;
use common::*;

/// Piecewise-linear interpolation through `(time, value)` keys.
fn lerp_keys(keys: &[(f32, f32)], t: f32) -> f32 {
    let i = keys.iter().rposition(|k| k.0 <= t).unwrap_or(0).min(keys.len() - 2);
    let ((t0, a), (t1, b)) = (keys[i], keys[i + 1]);
    a + (b - a) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
}

const CUBE_X: [(f32, f32); 3] = [(0.0, -0.8), (0.5, 0.0), (1.0, 0.8)];
const CUBE_Y: [(f32, f32); 3] = [(0.0, 0.5), (0.5, 0.8), (1.0, 0.5)];
const CUBE_ANGLE: [(f32, f32); 3] = [(0.0, 0.0), (0.5, 60.0), (1.0, 120.0)];
const LIGHT_X: [(f32, f32); 2] = [(0.0, -1.5), (1.0, 1.5)];
const CAMERA_X: [(f32, f32); 2] = [(0.0, -0.3), (1.0, 0.3)];

fn cube_ops(t: f32) -> String {
    format!(
        r#"<scale x="0.3" y="0.5" z="0.3"/><rotate y="1" angle="{}"/><translate x="{}" y="{}"/>"#,
        lerp_keys(&CUBE_ANGLE, t),
        lerp_keys(&CUBE_X, t),
        lerp_keys(&CUBE_Y, t)
    )
}

fn camera_lookat(t: f32) -> String {
    let x = lerp_keys(&CAMERA_X, t);
    format!(r#"<lookat origin="{x}, 1.6, 4" target="{x}, 0.4, 0" up="0, 1, 0"/>"#)
}

/// The test scene: a cube instanced from a group, a point light and the camera, each either
/// keyframed over the shutter `[0, 1]` (`at = None`) or placed still at time `at`. `rolling`
/// names a rolling shutter.
fn scene(integrator: &str, at: Option<f32>, rolling: &str) -> String {
    let (cube, light, camera) = match at {
        Some(t) => (
            format!(r#"<transform name="to_world">{}</transform>"#, cube_ops(t)),
            format!(
                r#"<transform name="to_world"><translate x="{}" y="2.5" z="1"/></transform>"#,
                lerp_keys(&LIGHT_X, t)
            ),
            format!(r#"<transform name="to_world">{}</transform>"#, camera_lookat(t)),
        ),
        None => {
            let keys = |f: &dyn Fn(f32) -> String, times: &[f32]| {
                times.iter().map(|&t| format!(r#"<transform time="{t}">{}</transform>"#, f(t))).collect::<String>()
            };
            let light_ops = |t: f32| format!(r#"<translate x="{}" y="2.5" z="1"/>"#, lerp_keys(&LIGHT_X, t));
            (
                format!(r#"<animation name="animation">{}</animation>"#, keys(&cube_ops, &[0.0, 0.5, 1.0])),
                format!(r#"<animation name="to_world">{}</animation>"#, keys(&light_ops, &[0.0, 1.0])),
                format!(r#"<animation name="to_world">{}</animation>"#, keys(&camera_lookat, &[0.0, 1.0])),
            )
        }
    };
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            <sensor type="perspective">
                <float name="fov" value="45"/>
                <float name="shutter_open" value="0"/>
                <float name="shutter_close" value="1"/>
                {rolling}
                {camera}
                <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
            </sensor>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="4"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf></shape>
            <shape type="shapegroup" id="g">
                <shape type="cube"><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf></shape>
            </shape>
            <shape type="instance"><ref id="g"/>{cube}</shape>
            <emitter type="point"><rgb name="intensity" value="12"/>{light}</emitter>
            <emitter type="constant"><rgb name="radiance" value="0.15"/></emitter>
        </scene>"#
    )
}

const PATH: &str = r#"<integrator type="path"><integer name="max_depth" value="3"/></integrator>"#;

/// `runs` independent estimates of the still-image mean over the shutter: each the mean of
/// `instants` stills at stratified times (offset per run), `spp` samples each.
fn mean_of_stills(integrator: &str, rolling: &str, runs: u64, instants: u32, spp: u32) -> Vec<Image> {
    (0..runs)
        .map(|run| {
            let mut sum: Option<Image> = None;
            for k in 0..instants {
                let t = (k as f32 + (run as f32 + 0.5) / runs as f32) / instants as f32;
                let img = render_scene(&load(&scene(integrator, Some(t), rolling)).unwrap(), spp, 100 + run, None)
                    .swap_remove(0);
                match &mut sum {
                    None => sum = Some(img),
                    Some(s) => s.pixels.iter_mut().zip(&img.pixels).for_each(|(a, b)| *a += *b),
                }
            }
            let mut s = sum.unwrap();
            s.pixels.iter_mut().for_each(|p| *p *= 1.0 / instants as f32);
            s
        })
        .collect()
}

fn blurred(integrator: &str, rolling: &str, runs: u64, spp: u32) -> Vec<Image> {
    let session = load(&scene(integrator, None, rolling)).unwrap();
    (0..runs).map(|seed| render_scene(&session, spp, seed, None).swap_remove(0)).collect()
}

/// Block means of the blurred render against those of the stills' mean; both estimate the same
/// image. A render that ignored time (everything at its first key) is far off, which the
/// test checks too, so that it cannot pass by accident.
#[test]
fn path_traced_motion_blur_is_the_mean_of_still_images() {
    // many runs of few samples: the z-test's standard errors come from the runs' spread
    let reference = block_stats(&mean_of_stills(PATH, "", 16, 16, 4), 4);
    let motion = block_stats(&blurred(PATH, "", 24, 32), 4);
    // both unbiased: no bias allowed beyond float rounding
    let (max_z, z_mean, ratio) = z_scores(&motion, &reference, 0.002);
    eprintln!("path: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}");
    assert!(max_z < 5.0 && z_mean.abs() < 4.0, "max |z| {max_z}, z of the mean {z_mean}");
    let still = block_stats(
        &(0..6)
            .map(|s| render_scene(&load(&scene(PATH, Some(0.0), "")).unwrap(), 32, s, None).swap_remove(0))
            .collect::<Vec<_>>(),
        4,
    );
    let (still_z, _, _) = z_scores(&still, &reference, 0.002);
    assert!(still_z > 10.0, "the first key alone is not told apart from the blur (max |z| {still_z})");
}

/// A rolling shutter: the path tracer (a time in each line's window) and the light tracer (a
/// time over the whole shutter, weighed by the line's exposure) give the same image, and it
/// differs from the global shutter's.
#[test]
fn rolling_shutter_agrees_between_path_and_light_tracing() {
    let rolling =
        r#"<string name="rolling_shutter_type" value="top"/><float name="rolling_shutter_duration" value="0.4"/>"#;
    let ptracer = r#"<integrator type="ptracer"><integer name="max_depth" value="3"/></integrator>"#;
    let path = block_stats(&blurred(PATH, rolling, 24, 32), 4);
    let light = block_stats(&blurred(ptracer, rolling, 24, 32), 4);
    let (max_z, z_mean, ratio) = z_scores(&light, &path, 0.002);
    eprintln!("ptracer vs path, rolling shutter: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}");
    assert!(max_z < 5.0 && z_mean.abs() < 4.0, "max |z| {max_z}, z of the mean {z_mean}");
    let global = block_stats(&blurred(PATH, "", 24, 32), 4);
    let (apart, _, _) = z_scores(&global, &path, 0.002);
    assert!(apart > 6.0, "the rolling shutter changed nothing (max |z| {apart})");
}

/// The photon mapper (progressive passes, one instant each) and SPPM (one instant per
/// iteration) converge to the path tracer's blurred image.
#[test]
fn photon_mapping_renders_motion_blur_by_instants_per_pass() {
    let path = block_stats(&blurred(PATH, "", 24, 32), 4);
    for (name, integrator) in [
        (
            "photonmapper",
            r#"<integrator type="photonmapper"><integer name="max_depth" value="3"/><integer name="photons_per_pass" value="4000"/><integer name="spp_per_pass" value="2"/></integrator>"#,
        ),
        (
            "sppm",
            r#"<integrator type="sppm"><integer name="max_depth" value="3"/><integer name="photon_count" value="4000"/></integrator>"#,
        ),
    ] {
        let pm = block_stats(&blurred(integrator, "", 16, 24), 4);
        let (max_z, z_mean) = with_bias_allowance(&pm, &path, true);
        let (raw_z, raw_mean, ratio) = z_scores(&pm, &path, 0.0);
        eprintln!(
            "{name} vs path, motion blur: max |z| {max_z:.2} ({raw_z:.2} without a bias allowance), z of the mean {z_mean:.2} ({raw_mean:.2}), ratio {ratio:.4}"
        );
        assert!(max_z < 5.0 && z_mean.abs() < 4.0, "{name}: max |z| {max_z}, z of the mean {z_mean}");
    }
}

/// One-shot photon maps hold one instant: a moving scene under an open shutter is refused in
/// that mode (with what to do) rather than rendered another way.
#[test]
fn one_shot_photon_maps_refuse_motion_blur() {
    let one_shot = r#"<integrator type="photonmapper"><boolean name="progressive" value="false"/></integrator>"#;
    let e = load_error(&scene(one_shot, None, ""));
    assert!(e.contains("one instant") && e.contains("progressive"), "{e}");
    // a still instant of the same scene renders one-shot
    assert!(load(&scene(one_shot, Some(0.5), "")).is_ok());
}

fn load_error(xml: &str) -> String {
    match load(xml) {
        Ok(_) => panic!("loaded a scene that should be refused"),
        Err(e) => e.to_string(),
    }
}

/// Bad animations and shutters are refused at their position with what is wrong.
#[test]
fn bad_animations_are_refused_with_their_position() {
    let with = |shape_extra: &str, sensor_extra: &str| {
        format!(
            r#"<scene version="3.0.0">
<sensor type="perspective">{sensor_extra}<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
<emitter type="constant"/>
<shape type="shapegroup" id="g"><shape type="sphere"/></shape>
{shape_extra}
</scene>"#
        )
    };
    let cases = [
        (
            with(
                r#"<shape type="instance"><ref id="g"/><animation name="animation"><transform time="1"/><transform time="0.5"/></animation></shape>"#,
                "",
            ),
            "strictly increasing time",
            "5:",
        ),
        (
            with(r#"<shape type="instance"><ref id="g"/><animation name="animation"></animation></shape>"#, ""),
            "at least one",
            "5:",
        ),
        (
            with(
                r#"<shape type="instance"><ref id="g"/><animation name="animation"><translate x="1"/></animation></shape>"#,
                "",
            ),
            "cannot stand in an <animation>",
            "5:",
        ),
        (
            with(
                r#"<shape type="instance"><ref id="g"/><animation name="animation"><transform time="0"><scale value="0"/></transform></animation></shape>"#,
                "",
            ),
            "scale of zero",
            "5:",
        ),
        (
            with(
                r#"<shape type="sphere"><animation name="to_world"><transform time="0"/><transform time="1"><translate x="1"/></transform></animation></shape>"#,
                "",
            ),
            "cannot be keyframed here",
            "5:",
        ),
        (
            with(
                r#"<emitter type="point"><point name="position" value="0, 1, 0"/><animation name="to_world"><transform time="0"/><transform time="1"><translate x="1"/></transform></animation></emitter>"#,
                "",
            ),
            "takes its position from its to_world animation",
            "5:",
        ),
        (
            with("", r#"<float name="shutter_open" value="1"/><float name="shutter_close" value="0.5"/>"#),
            "shutter_close",
            "2:",
        ),
        (
            with(
                "",
                r#"<float name="shutter_close" value="1"/><string name="rolling_shutter_type" value="diagonal"/>"#,
            ),
            "rolling_shutter_type",
            "2:",
        ),
        (
            with("", r#"<float name="shutter_close" value="1"/><float name="rolling_shutter_duration" value="2"/>"#),
            "rolling_shutter_duration",
            "2:",
        ),
        (
            with("", r#"<float name="shutter_close" value="1"/><string name="rolling_shutter_type" value="top"/>"#),
            "needs 'rolling_shutter_duration' above 0",
            "2:",
        ),
        (
            with(
                r#"<shape type="instance"><ref id="g"/><animation name="animation"><transform time="0"/></animation><transform name="to_world"/></shape>"#,
                "",
            ),
            "either a to_world or an animation",
            "5:",
        ),
    ];
    for (xml, what, line) in cases {
        let msg = load_error(&xml);
        assert!(msg.contains(what), "expected '{what}' in: {msg}");
        assert!(msg.contains(&format!("inline.xml:{line}")), "expected line {line} in: {msg}");
    }
}

/// A static scene with an open shutter draws no time: its image is the image without the
/// shutter, sample for sample.
#[test]
fn an_open_shutter_on_a_still_scene_changes_nothing() {
    let a = scene(PATH, Some(0.3), "");
    let b = a.replace(r#"<float name="shutter_close" value="1"/>"#, r#"<float name="shutter_close" value="0"/>"#);
    assert_ne!(a, b);
    let ia = render_scene(&load(&a).unwrap(), 4, 1, None).swap_remove(0);
    let ib = render_scene(&load(&b).unwrap(), 4, 1, None).swap_remove(0);
    assert_eq!(ia.pixels, ib.pixels);
}

/// Mitsuba's scene-level `emitter_tree` boolean (which the motion-blur test scenes carry) is
/// accepted; any other property directly in `<scene>` is still an error.
#[test]
fn scene_level_emitter_tree_is_accepted() {
    let xml = |prop: &str| {
        format!(
            r#"<scene version="3.0.0">
{prop}
<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
<emitter type="constant"/><shape type="sphere"/>
</scene>"#
        )
    };
    assert!(load(&xml(r#"<boolean name="emitter_tree" value="false"/>"#)).is_ok());
    let msg = load_error(&xml(r#"<boolean name="emitter_trees" value="false"/>"#));
    assert!(msg.contains("cannot stand directly in <scene>") && msg.contains("inline.xml:2:"), "{msg}");
    let msg = load_error(&xml(r#"<integer name="emitter_tree" value="1"/>"#));
    assert!(msg.contains("cannot stand directly in <scene>"), "{msg}");
}

/// Passes of a motion-blurred photon-mapper render rendered apart (out of order, as machines
/// would) merge to one machine's image bit for bit: each pass's instant, photons and radii
/// depend only on the seed and the pass.
#[test]
fn motion_blurred_photon_mapping_splits_across_machines() {
    use caustica::render::{Budget, Silent};
    use caustica::session::RenderSettings;
    let mut s =
        load(&scene(r#"<integrator type="photonmapper"><integer name="max_depth" value="3"/></integrator>"#, None, ""))
            .unwrap();
    s.set_param("spp_per_pass", "2").unwrap();
    s.set_param("photons_per_pass", "2000").unwrap();
    let samples = 9;
    let settings = RenderSettings { budget: Budget::samples(samples), seed: Some(3), threads: Some(2) };
    let one = s.render(&settings, &Silent);
    let n = s.pass_plan(Some(samples)).unwrap().len() as u32;
    assert!(n >= 3);
    let batches: Vec<_> = [2..n, 1..2, 0..1]
        .iter()
        .map(|r| s.render_passes(Some(samples), r.clone(), &settings, &Silent).unwrap().unwrap())
        .collect();
    let merged = s.merge_passes(&batches).unwrap();
    assert_eq!(merged.image().pixels, one.image().pixels);
}

/// The shutter's factors act only under motion blur: a still scene with a rolling shutter
/// renders alike by path, light tracing and SPPM, and SPPM keeps a filter's negative lobes.
#[test]
fn a_still_scene_ignores_the_rolling_shutter_and_keeps_filter_lobes() {
    let rolling =
        r#"<string name="rolling_shutter_type" value="top"/><float name="rolling_shutter_duration" value="0.3"/>"#;
    let still = |integrator: &str, filter: &str| {
        let xml = scene(integrator, Some(0.4), rolling).replace(r#"<rfilter type="box"/>"#, filter);
        let session = load(&xml).unwrap();
        block_stats(&(0..16).map(|seed| render_scene(&session, 16, seed, None).swap_remove(0)).collect::<Vec<_>>(), 4)
    };
    let reference = still(PATH, r#"<rfilter type="box"/>"#);
    for (name, integrator) in [
        ("ptracer", r#"<integrator type="ptracer"><integer name="max_depth" value="3"/></integrator>"#),
        (
            "sppm",
            r#"<integrator type="sppm"><integer name="max_depth" value="3"/><integer name="photon_count" value="4000"/></integrator>"#,
        ),
    ] {
        let a = still(integrator, r#"<rfilter type="box"/>"#);
        // ptracer is unbiased; SPPM may keep 6 % of bias per block and 1 % in the mean
        let (max_z, z_mean) = with_bias_allowance(&a, &reference, name == "sppm");
        assert!(max_z < 5.0 && z_mean.abs() < 4.0, "{name}: max |z| {max_z}, z of the mean {z_mean}");
    }
    let lanczos = r#"<rfilter type="lanczos"/>"#;
    let sppm = still(
        r#"<integrator type="sppm"><integer name="max_depth" value="3"/><integer name="photon_count" value="4000"/></integrator>"#,
        lanczos,
    );
    let (max_z, z_mean) = with_bias_allowance(&sppm, &still(PATH, lanczos), true);
    assert!(max_z < 5.0 && z_mean.abs() < 4.0, "sppm, lanczos: max |z| {max_z}, z of the mean {z_mean}");
}

/// The largest block z and the z of the mean of `a` against `b`, allowing a consistent
/// estimator (`biased`) at most 6 % of bias per block (5 × 1.2 %) and 1 % in the mean
/// (4 × 0.25 %) beyond both estimates' noise, and an unbiased one nothing but float rounding.
fn with_bias_allowance(a: &[(f64, f64)], b: &[(f64, f64)], biased: bool) -> (f64, f64) {
    let (block, mean) = if biased { (0.012, 0.0025) } else { (0.002, 0.002) };
    (z_scores(a, b, block).0, z_scores(a, b, mean).1)
}
