//! The light tracer (`ptracer`) against the path tracer: the same scene, independent seeds,
//! compared block by block with a z-test, so a wrong importance, splat filter or adjoint BSDF
//! shows as a significant difference rather than as a threshold to tune.

mod common;

use common::*;

/// A room lit by a sphere light and a dim sky: a diffuse floor and a low back wall (the sky
/// shows above it), a red box, a small visible light, and a glass sphere out of view under the
/// main light, whose caustic on the floor the light tracer finds easily (a light tracer cannot
/// see specular surfaces themselves, so none is in view). `sensor` is the sensor's type and
/// extra parameters.
fn room(integrator: &str, sensor: (&str, &str), filter: &str) -> String {
    let (kind, extra) = sensor;
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            <sensor type="{kind}"><float name="fov" value="55"/>{extra}
                <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.3, 0" up="0, 1, 0"/></transform>
                <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="24"/>{filter}</film></sensor>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.6"/></bsdf></shape>
            <shape type="rectangle"><transform name="to_world"><scale x="3" y="0.8"/><translate y="0.8" z="-1.5"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.6, 0.7"/></bsdf></shape>
            <shape type="cube"><transform name="to_world"><scale value="0.3"/><rotate y="1" angle="30"/><translate x="-0.9" y="0.3" z="-0.3"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.2, 0.1"/></bsdf></shape>
            <shape type="sphere"><point name="center" x="0.3" y="2.1" z="0.6"/><float name="radius" value="0.3"/>
                <bsdf type="dielectric"/></shape>
            <shape type="sphere"><point name="center" x="0.3" y="2.75" z="0.6"/><float name="radius" value="0.12"/>
                <emitter type="area"><rgb name="radiance" value="60"/></emitter></shape>
            <shape type="sphere"><point name="center" x="-1.2" y="0.9" z="-1.0"/><float name="radius" value="0.08"/>
                <emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>
            <emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>
        </scene>"#
    )
}

const PINHOLE: (&str, &str) = ("perspective", "");
const THIN_LENS: (&str, &str) =
    ("thinlens", r#"<float name="aperture_radius" value="0.08"/><float name="focus_distance" value="4.2"/>"#);

fn renders(xml: &str, spp: u32, seeds: std::ops::Range<u64>) -> Vec<caustica::image_io::Image> {
    let session = load(xml).unwrap();
    seeds.map(|s| render_scene(&session, spp, s, None).swap_remove(0)).collect()
}

/// Both estimators of the same image, 8 seeds each: no 2×2 block may differ by more than 4.5
/// standard errors (about one chance in 3000 per block for a correct estimator), nor the whole
/// image's mean by more than 4.
fn assert_agree(sensor: (&str, &str), filter: &str, max_depth: i32) {
    let depth = format!(r#"<integer name="max_depth" value="{max_depth}"/>"#);
    let path = renders(&room(&format!(r#"<integrator type="path">{depth}</integrator>"#), sensor, filter), 256, 0..8);
    let light =
        renders(&room(&format!(r#"<integrator type="ptracer">{depth}</integrator>"#), sensor, filter), 256, 100..108);
    let (max_z, z_mean, ratio) = z_scores(&block_stats(&light, 2), &block_stats(&path, 2), 0.002);
    assert!(
        max_z < 4.5 && z_mean.abs() < 4.0,
        "{}: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}",
        sensor.0
    );
}

#[test]
fn light_tracer_agrees_with_path_tracer_through_a_pinhole() {
    assert_agree(PINHOLE, r#"<rfilter type="box"/>"#, 6);
}

#[test]
fn light_tracer_agrees_with_path_tracer_through_a_thin_lens_with_a_tent_filter() {
    assert_agree(THIN_LENS, r#"<rfilter type="tent"/>"#, 6);
}

#[test]
fn light_tracer_with_max_depth_one_shows_only_the_lights() {
    // the sky and the small light are all there is: the estimators agree, and the floor is black
    assert_agree(PINHOLE, r#"<rfilter type="gaussian"/>"#, 1);
    let xml = room(r#"<integrator type="ptracer"><integer name="max_depth" value="1"/></integrator>"#, PINHOLE, "");
    let light = renders(&xml, 16, 0..1).swap_remove(0);
    assert!(light.pixels[light.pixels.len() - 1].max_channel() == 0.0, "the floor is black");
}
