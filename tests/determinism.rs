//! The same seed gives the same image, bit for bit, at any thread count.

mod common;

use common::*;

fn scene_xml(integrator: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            {}
            <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
                <boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.5, 0.4"/></bsdf></shape>
            <shape type="sphere"><float name="radius" value="0.8"/><point name="center" x="-1" y="-2.2" z="0.5"/><bsdf type="dielectric"/></shape>
            <shape type="sphere"><float name="radius" value="0.8"/><point name="center" x="1" y="-2.2" z="-0.5"/><bsdf type="conductor"/></shape>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.5"/><translate y="2.99"/></transform>
                <emitter type="area"><rgb name="radiance" value="20"/></emitter></shape>
            <emitter type="point"><point name="position" x="0" y="1" z="1"/><rgb name="intensity" value="2"/></emitter>
        </scene>"#,
        // sensor inside the box, a wide filter so that tiles share pixels
        r#"<sensor type="perspective"><float name="fov" value="70"/>
            <transform name="to_world"><lookat origin="0, 0, -2.9" target="0, -0.5, 0" up="0, 1, 0"/></transform>
            <sampler type="ldsampler"><integer name="sample_count" value="4"/></sampler>
            <film type="hdrfilm"><integer name="width" value="40"/><integer name="height" value="30"/><rfilter type="gaussian"/></film></sensor>"#
    )
}

fn assert_same_at_1_and_2_threads(integrator: &str) {
    let loaded = load(&scene_xml(integrator)).unwrap();
    let a = render_scene(&loaded, 8, 42, Some(1));
    let b = render_scene(&loaded, 8, 42, Some(2));
    for (la, lb) in a.iter().zip(&b) {
        let bits = |img: &caustica::image_io::Image| {
            img.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>()
        };
        assert_eq!(bits(la), bits(lb), "{integrator}: images differ between 1 and 2 threads");
    }
    // and another seed gives another image
    let c = render_scene(&loaded, 8, 43, Some(2));
    assert_ne!(a[0].pixels, c[0].pixels);
}

#[test]
fn path_tracer_is_thread_count_independent() {
    assert_same_at_1_and_2_threads(r#"<integrator type="path"><integer name="max_depth" value="8"/></integrator>"#);
}

#[test]
fn photon_mapper_is_thread_count_independent() {
    assert_same_at_1_and_2_threads(
        r#"<integrator type="photonmapper"><integer name="photons_per_pass" value="20000"/><integer name="caustic_photons_per_pass" value="20000"/></integrator>"#,
    );
    assert_same_at_1_and_2_threads(
        r#"<integrator type="photonmapper"><boolean name="progressive" value="false"/><integer name="global_photons" value="20000"/><integer name="caustic_photons" value="20000"/></integrator>"#,
    );
}

#[test]
fn sppm_is_thread_count_independent() {
    assert_same_at_1_and_2_threads(
        r#"<integrator type="sppm"><integer name="photon_count" value="5000"/></integrator>"#,
    );
}

#[test]
fn light_tracer_is_thread_count_independent() {
    assert_same_at_1_and_2_threads(r#"<integrator type="ptracer"><integer name="max_depth" value="8"/></integrator>"#);
}

#[test]
fn bidirectional_integrators_are_thread_count_independent() {
    assert_same_at_1_and_2_threads(r#"<integrator type="vcm"><integer name="max_depth" value="8"/></integrator>"#);
    assert_same_at_1_and_2_threads(r#"<integrator type="bdpt"><integer name="max_depth" value="8"/></integrator>"#);
}
