//! The photon mapper against the path tracer and analytic answers, and the corner fix.

mod common;

use caustica::compare::{block_average, compare, crop};
use caustica::image_io::Image;
use common::*;

/// A closed 6×6×6 box with diffuse walls of reflectance `walls` and a square ceiling light,
/// seen from `origin` towards `target` at 32² (16 spp, box filter), holding the shapes `inside`;
/// `integrator` is the `<integrator>` element.
fn lit_box(integrator: &str, (origin, target, fov): (&str, &str, f32), walls: &str, inside: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            <sensor type="perspective"><float name="fov" value="{fov}"/>
                <transform name="to_world"><lookat origin="{origin}" target="{target}" up="0, 1, 0"/></transform>
                <sampler type="ldsampler"><integer name="sample_count" value="16"/></sampler>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film></sensor>
            <shape type="cube"><transform name="to_world"><scale value="3"/></transform><boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="{walls}"/></bsdf></shape>
            {inside}
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.6"/><translate y="2.99"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="15"/></emitter></shape>
        </scene>"#
    )
}

/// The view into the box from the middle of its front wall.
const FRONT_VIEW: (&str, &str, f32) = ("0, 0, -2.9", "0, -0.2, 0", 75.0);

/// The closed box with coloured walls and a white box inside.
fn closed_box(integrator: &str) -> String {
    lit_box(
        integrator,
        FRONT_VIEW,
        "0.7, 0.5, 0.3",
        r#"<bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>
            <shape type="cube"><transform name="to_world"><scale x="0.8" y="1.2" z="0.8"/><rotate y="1" angle="25"/><translate x="0.8" y="-1.8" z="0.6"/></transform><ref id="white"/></shape>"#,
    )
}

/// Renders `scene(path)` with the path tracer at 1024 spp (seed 1) and `scene(other)` at `spp`
/// (seed 2): (the estimate, its reference).
fn against_path_tracer(scene: impl Fn(&str) -> String, path: &str, other: &str, spp: u32) -> (Image, Image) {
    let reference = render_scene(&load(&scene(path)).unwrap(), 1024, 1, None).swap_remove(0);
    let img = render_scene(&load(&scene(other)).unwrap(), spp, 2, None).swap_remove(0);
    (img, reference)
}

/// The parameters of each mode for the small test boxes: one-shot maps of 200 000 stored
/// photons with 512 gather rays per pixel, or progressive passes of 100 000 photons.
const MODES: [(&str, &str); 2] = [
    (
        "one-shot",
        r#"<boolean name="progressive" value="false"/><integer name="global_photons" value="200000"/><integer name="gather_samples" value="512"/>"#,
    ),
    ("progressive", r#"<integer name="photons_per_pass" value="100000"/>"#),
];

#[test]
fn photon_mapper_agrees_with_path_tracer_in_a_closed_diffuse_box() {
    for (mode, params) in MODES {
        let (img, reference) = &against_path_tracer(
            closed_box,
            r#"<integrator type="path"/>"#,
            &format!(r#"<integrator type="photonmapper">{params}</integrator>"#),
            16,
        );
        let c = compare(img, reference).unwrap();
        assert!((c.ratio - 1.0).abs() < 0.02, "{mode}: mean ratio {c}");
        let blocks = compare(&block_average(img, 4), &block_average(reference, 4)).unwrap();
        assert!(blocks.relmse < 0.002, "{mode}: 4×4 blocks: {blocks}");
    }
}

/// With a short `max_depth`, every estimate (light sampling, final gathering, the caustic map,
/// and in one-shot mode the precomputed irradiance at gather hits) must stop at the same path
/// length as the path tracer's.
#[test]
fn photon_mapper_honours_a_short_max_depth() {
    for (mode, params) in MODES {
        for depth in [3, 4] {
            let (img, reference) = &against_path_tracer(
                closed_box,
                &format!(r#"<integrator type="path"><integer name="max_depth" value="{depth}"/></integrator>"#),
                &format!(
                    r#"<integrator type="photonmapper"><integer name="max_depth" value="{depth}"/>{params}</integrator>"#
                ),
                16,
            );
            let c = compare(img, reference).unwrap();
            assert!((c.ratio - 1.0).abs() < 0.015, "{mode}, max_depth {depth}: mean ratio {c}");
        }
    }
}

/// pbrt's analytic sphere, now through photon maps and final gathering.
/// Inside a diffuse sphere of albedo 0.5 with a point light of intensity π at its centre,
/// every point has radiance 1 (pbrt's test): in both of the photon mapper's modes.
#[test]
fn photon_mapper_analytic_sphere() {
    for mode in ["true", "false"] {
        let photons = if mode == "true" { "photons_per_pass" } else { "global_photons" };
        let xml = format!(
            r#"<scene version="3.0.0">
        <integrator type="photonmapper"><boolean name="progressive" value="{mode}"/><integer name="{photons}" value="200000"/></integrator>
        <sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><lookat origin="0, 0, 0.3" target="0, 0, 1" up="0, 1, 0"/></transform>
            <sampler type="ldsampler"><integer name="sample_count" value="16"/></sampler>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film></sensor>
        <shape type="sphere"><float name="radius" value="1"/><boolean name="flip_normals" value="true"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
        <emitter type="point"><point name="position" x="0" y="0" z="0"/><rgb name="intensity" value="3.14159265"/></emitter>
    </scene>"#
        );
        let loaded = load(&xml).unwrap();
        // the progressive mode's per-pixel counts grow with its samples: give it more
        let spp = if mode == "true" { 256 } else { 16 };
        let img = &render_scene(&loaded, spp, 3, None)[0];
        let m = mean(img);
        assert!((m - 1.0).abs() < 0.025, "progressive {mode}: mean radiance {m}");
        for p in &img.pixels {
            assert!((p.mean() - 1.0).abs() < 0.06, "progressive {mode}: {p:?}");
        }
    }
}

/// The corner of a room seen by reading the global map directly (no final gathering), with
/// the one-shot mode's `k`-nearest estimates: the plain estimate brightens the corner, because
/// photons of the adjacent walls fall inside the search sphere; excluding photons whose normal
/// disagrees, with a cone filter, removes that.
#[test]
fn normal_test_removes_corner_brightening() {
    let corner_scene = |integrator: &str| lit_box(integrator, ("1.2, -1.6, 1.2", "2.5, -2.8, 2.5", 50.0), "0.6", "");
    // the path tracer's indirect light only: all of it minus paths of two segments
    let full = load(&corner_scene(r#"<integrator type="path"/>"#)).unwrap();
    let direct =
        load(&corner_scene(r#"<integrator type="path"><integer name="max_depth" value="2"/></integrator>"#)).unwrap();
    let (a, b) = (&render_scene(&full, 1024, 1, None)[0], &render_scene(&direct, 1024, 1, None)[0]);
    let mut indirect = a.clone();
    for (p, q) in indirect.pixels.iter_mut().zip(&b.pixels) {
        *p = *p - *q;
    }
    let pm = |extra: &str| {
        let xml = corner_scene(&format!(
            r#"<integrator type="photonmapper"><boolean name="progressive" value="false"/><boolean name="final_gather" value="false"/><integer name="global_photons" value="1000000"/>{extra}</integrator>"#
        ));
        let mut session = caustica::session::Session::load_str(
            &xml,
            std::path::Path::new("corner.xml"),
            &caustica::scene::build::LoadOptions { ..Default::default() },
        )
        .unwrap();
        session.set_aovs(&["indirect"]).unwrap();
        let settings = caustica::session::RenderSettings {
            budget: caustica::render::Budget::samples(16),
            seed: Some(5),
            threads: None,
        };
        let out = session.render(&settings, &caustica::render::Silent);
        caustica::image_io::Image { width: 32, height: 32, pixels: out.film.develop(1) }
    };
    let plain = pm(r#"<float name="normal_threshold" value="-1"/><string name="filter" value="none"/>"#);
    let fixed = pm("");
    // the corner is in the image's centre
    let region = (10, 10, 22, 22);
    let (r, p, f) = (crop(&indirect, region).unwrap(), crop(&plain, region).unwrap(), crop(&fixed, region).unwrap());
    let plain_err = compare(&p, &r).unwrap();
    let fixed_err = compare(&f, &r).unwrap();
    eprintln!("plain {plain_err}\nfixed {fixed_err}");
    assert!(plain_err.ratio > 1.05, "the plain estimate should brighten the corner: {plain_err}");
    assert!(
        (fixed_err.ratio - 1.0).abs() < (plain_err.ratio - 1.0).abs() / 2.0,
        "plain {plain_err}\nfixed {fixed_err}"
    );
    // per 4×4 block, where the reference's own noise no longer hides the corner's bias
    let block = |x: &caustica::image_io::Image| caustica::compare::block_average(x, 4);
    let (plain_b, fixed_b) = (compare(&block(&p), &block(&r)).unwrap(), compare(&block(&f), &block(&r)).unwrap());
    assert!(fixed_b.relmse < plain_b.relmse, "per block: plain {plain_b}\nfixed {fixed_b}");
}

#[test]
fn sppm_agrees_with_path_tracer_in_a_closed_diffuse_box() {
    let (img, reference) = &against_path_tracer(
        closed_box,
        r#"<integrator type="path"/>"#,
        r#"<integrator type="sppm"><integer name="photon_count" value="100000"/></integrator>"#,
        64,
    );
    let c = compare(img, reference).unwrap();
    assert!((c.ratio - 1.0).abs() < 0.02, "mean ratio {c}");
    let blocks = compare(&block_average(img, 4), &block_average(reference, 4)).unwrap();
    assert!(blocks.relmse < 0.003, "4×4 blocks: {blocks}");
}

/// A closed box whose floor holds a tilted rough metal plate that throws the ceiling light onto
/// the back wall (about a tenth of the image). The photon mapper splits that light between the
/// caustic map and final gathering by the plate's caustic weight; a mismatch between the two
/// would count part of it twice or not at all.
fn box_with_glossy_plate(integrator: &str, alpha: f32) -> String {
    let plate = format!(
        r#"<shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="2"/><rotate x="1" angle="25"/><translate y="-2.5"/></transform>
            <bsdf type="roughconductor"><string name="material" value="none"/><float name="alpha" value="{alpha}"/></bsdf></shape>"#
    );
    lit_box(integrator, FRONT_VIEW, "0.7, 0.5, 0.3", &plate)
}

#[test]
fn photon_mapper_agrees_with_path_tracer_through_a_near_specular_plate() {
    // mostly caustic map, an even split, mostly final gathering
    for alpha in [0.05, 0.15, 0.3] {
        let (img, reference) = &against_path_tracer(
            |i| box_with_glossy_plate(i, alpha),
            r#"<integrator type="path"/>"#,
            r#"<integrator type="photonmapper"/>"#,
            64,
        );
        let c = compare(img, reference).unwrap();
        assert!((c.ratio - 1.0).abs() < 0.02, "α = {alpha}: mean ratio {c}");
        // the back wall's lit band, where the plate's reflection lands
        let (a, b) = (crop(img, (4, 8, 28, 20)).unwrap(), crop(reference, (4, 8, 28, 20)).unwrap());
        let band = compare(&a, &b).unwrap();
        assert!((band.ratio - 1.0).abs() < 0.03, "α = {alpha}: back wall {band}");
    }
}

/// Spheres of radius 0.08 on a white floor, small against the photon discs (about 0.05 to
/// 0.2 here): gather rays that hit them read estimates whose disc covers much of a sphere. The
/// normal test must not drop the sphere's own photons there (its normals turn within the
/// disc), or the light the spheres throw onto the floor is lost: 2.3 % of the image with the
/// plain normal test at 256 samples.
fn box_with_small_spheres(integrator: &str) -> String {
    let mut spheres = String::new();
    for i in 0..5 {
        for j in 0..5 {
            let (x, z, y) = (-0.8 + 0.4 * i as f32, -0.8 + 0.4 * j as f32, -2.9 + 0.1 * ((i + j) % 3) as f32);
            spheres += &format!(
                r#"<shape type="sphere"><float name="radius" value="0.08"/><point name="center" x="{x}" y="{y}" z="{z}"/>
                    <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf></shape>"#
            );
        }
    }
    lit_box(integrator, ("0, -1.9, -2.2", "0, -2.9, 0", 50.0), "0.9", &spheres)
}

#[test]
fn photon_mapper_lights_objects_smaller_than_its_lookup_radius() {
    let (img, reference) = &against_path_tracer(
        box_with_small_spheres,
        r#"<integrator type="path"/>"#,
        r#"<integrator type="photonmapper"/>"#,
        256,
    );
    let c = compare(img, reference).unwrap();
    assert!((c.ratio - 1.0).abs() < 0.01, "mean ratio {c}");
    // no fireflies: the reference's own noise at 1024 samples is most of this
    assert!(c.relmse < 0.003, "{c}");
}

/// A box holding a large cube of smooth plastic under the ceiling light: its coating throws the
/// light onto the walls (a caustic through a coating), gather rays from the walls hit the cube
/// and must see its coating's reflection as well as its base, and the camera sees the coating.
/// With `final_gather` off the global map is read at the first hit: the coating seen directly
/// must still reflect the room.
fn box_with_plastic(integrator: &str) -> String {
    lit_box(
        integrator,
        FRONT_VIEW,
        "0.6, 0.6, 0.6",
        r#"<shape type="cube"><transform name="to_world"><scale x="1.2" y="0.8" z="1.2"/><rotate y="1" angle="30"/><translate y="-2.2"/></transform>
            <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.3, 0.6"/></bsdf></shape>"#,
    )
}

#[test]
fn plastic_coatings_are_seen_and_gathered() {
    for fg in ["true", "false"] {
        let (img, reference) = &against_path_tracer(
            box_with_plastic,
            r#"<integrator type="path"/>"#,
            &format!(r#"<integrator type="photonmapper"><boolean name="final_gather" value="{fg}"/></integrator>"#),
            128,
        );
        let c = compare(img, reference).unwrap();
        assert!((c.ratio - 1.0).abs() < 0.015, "final_gather {fg}: mean ratio {c}");
        // the cube, in the lower middle of the image
        let (a, b) = (crop(img, (8, 16, 24, 28)).unwrap(), crop(reference, (8, 16, 24, 28)).unwrap());
        let cube = compare(&a, &b).unwrap();
        assert!((cube.ratio - 1.0).abs() < 0.03, "final_gather {fg}: the cube {cube}");
    }
}

/// Photon depths beyond 15 must be told apart: in a box of walls that reflect 95 %, paths of 17
/// and more segments still carry a few percent of the light, which `max_depth` 18 must cut
/// where the path tracer cuts it.
#[test]
fn photon_mapper_honours_a_max_depth_beyond_sixteen() {
    let bright = |integrator: &str| lit_box(integrator, FRONT_VIEW, "0.95", "");
    let (img, reference) = &against_path_tracer(
        bright,
        r#"<integrator type="path"><integer name="max_depth" value="18"/></integrator>"#,
        r#"<integrator type="photonmapper"><integer name="max_depth" value="18"/></integrator>"#,
        64,
    );
    let c = compare(img, reference).unwrap();
    assert!((c.ratio - 1.0).abs() < 0.007, "mean ratio {c}");
}

/// The photon mapper's caustic against an independent estimate: a glass ball above a diffuse
/// floor under a small light, its caustic seen from low down, path-traced at 4096 samples with
/// four seeds. Over the band of floor that holds the caustic (about 40 % of the light there),
/// the mean must agree within its noise plus 0.5 % (Welch's z below 4.5), and each 4×4 block
/// within its noise plus 3 % for the kernel's blur, which the progressive radius has not yet
/// shrunk away at 256 samples. A caustic map 10 % short fails the mean.
#[test]
fn photon_mapper_caustic_matches_a_path_traced_reference() {
    let scene = |integrator: &str| {
        lit_box(
            integrator,
            ("0, -2.2, -2.8", "0, -2.9, 0.3", 40.0),
            "0.7",
            r#"<shape type="sphere"><point name="center" x="0" y="-1.9" z="0.3"/><float name="radius" value="0.6"/><bsdf type="dielectric"/></shape>"#,
        )
    };
    // the band of floor under the ball where its caustic lies, (8, 16) to (24, 20): the path
    // tracer renders only that window of the film
    let window = r#"<integer name="crop_offset_x" value="8"/><integer name="crop_offset_y" value="16"/>
        <integer name="crop_width" value="16"/><integer name="crop_height" value="4"/><rfilter type="box"/>"#;
    let path = load(&scene(r#"<integrator type="path"/>"#).replace(r#"<rfilter type="box"/>"#, window)).unwrap();
    let pm = load(&scene(
        r#"<integrator type="photonmapper"><integer name="photons_per_pass" value="50000"/></integrator>"#,
    ))
    .unwrap();
    let reference: Vec<_> = (0..4).map(|s| render_scene(&path, 4096, 10 + s, None).swap_remove(0)).collect();
    assert_eq!((reference[0].width, reference[0].height), (16, 4));
    let estimate: Vec<_> = (0..4).map(|s| render_scene(&pm, 256, 20 + s, None).swap_remove(0)).collect();
    let cut = |v: &[caustica::image_io::Image]| v.iter().map(|i| crop(i, (8, 16, 24, 20)).unwrap()).collect::<Vec<_>>();
    let (a, b) = (block_stats(&cut(&estimate), 4), block_stats(&reference, 4));
    let (max_z, _, ratio) = z_scores(&a, &b, 0.03);
    let (_, z_mean, _) = z_scores(&a, &b, 0.005);
    assert!(max_z < 4.5 && z_mean.abs() < 4.5, "max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}");
}

/// The caustic weight's roughness scale (α₀ = 0.15) is no threshold: it splits the light
/// between the caustic map and final gathering smoothly, so plates of roughness just below and
/// just above it render alike (within their noise), as nearly the same scene should.
#[test]
fn photon_mapper_is_continuous_in_roughness_across_the_caustic_weights_scale() {
    let pm = r#"<integrator type="photonmapper"><integer name="photons_per_pass" value="30000"/><integer name="caustic_photons_per_pass" value="30000"/></integrator>"#;
    let runs = |alpha: f32| {
        let session = load(&box_with_glossy_plate(pm, alpha)).unwrap();
        (0..8).map(|seed| render_scene(&session, 16, 30 + seed, None).swap_remove(0)).collect::<Vec<_>>()
    };
    let (below, above) = (block_stats(&runs(0.149), 4), block_stats(&runs(0.151), 4));
    let (max_z, z_mean, ratio) = z_scores(&below, &above, 0.002);
    assert!(
        max_z < 5.0 && z_mean.abs() < 4.0,
        "α 0.149 against 0.151: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}"
    );
}
