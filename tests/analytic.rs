//! Scenes with known answers: they check the integrators' energy bookkeeping end to end.

mod common;

use common::*;

/// pbrt's analytic test: inside a diffuse sphere of albedo 0.5 and radius 1, a point light of
/// intensity π at the centre gives every wall point radiance 0.5 (direct) + 0.5·0.5 + … = 1.
#[test]
fn point_light_in_diffuse_sphere_gives_unit_radiance() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="-1"/><integer name="rr_depth" value="100"/></integrator>
            {}
            <shape type="sphere">
                <float name="radius" value="1"/>
                <boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
            </shape>
            <emitter type="point"><point name="position" x="0" y="0" z="0"/><rgb name="intensity" value="3.14159265"/></emitter>
        </scene>"#,
        sensor("0, 0, 0.3", "0, 0, 1", 60.0, 8, 1)
    );
    let loaded = load(&xml).unwrap();
    let img = &render_scene(&loaded, 1024, 1, None)[0];
    for (i, p) in img.pixels.iter().enumerate() {
        for c in p.to_array() {
            assert!((c - 1.0).abs() < 0.025, "pixel {i}: radiance {p:?}, expected 1");
        }
    }
}

/// A closed emitting sphere with diffuse albedo ρ and radiance Le: L = Le / (1 − ρ). Exercises
/// area-light sampling, MIS and Russian roulette together.
#[test]
fn emissive_furnace_sphere() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
            {}
            <shape type="sphere">
                <float name="radius" value="2"/>
                <boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter>
            </shape>
        </scene>"#,
        sensor("0.5, 0.2, 0", "0, 0, 1", 80.0, 8, 1)
    );
    let loaded = load(&xml).unwrap();
    let img = &render_scene(&loaded, 512, 2, None)[0];
    let expect = [1.0 / 0.2, 1.0 / 0.5, 1.0 / 0.8];
    let mut sums = [0.0f64; 3];
    for p in &img.pixels {
        for c in 0..3 {
            sums[c] += p[c] as f64 / img.pixels.len() as f64;
        }
    }
    for c in 0..3 {
        assert!((sums[c] / expect[c] - 1.0).abs() < 0.02, "channel {c}: {} vs {}", sums[c], expect[c]);
    }
}

/// A glass sphere inside a white furnace neither creates nor loses energy: every pixel sees
/// the environment's radiance (dielectric interfaces conserve radiance along a path that
/// leaves the way it came in, η² factors cancelling).
#[test]
fn glass_in_white_furnace_is_invisible() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="-1"/><integer name="rr_depth" value="200"/></integrator>
            {}
            <shape type="sphere"><float name="radius" value="1"/><bsdf type="dielectric"/></shape>
            <emitter type="constant"><rgb name="radiance" value="0.7"/></emitter>
        </scene>"#,
        sensor("0, 0, -4", "0, 0, 0", 40.0, 8, 1)
    );
    let loaded = load(&xml).unwrap();
    let img = &render_scene(&loaded, 256, 3, None)[0];
    for p in &img.pixels {
        assert!((p.mean() - 0.7).abs() < 0.01, "{p:?}");
    }
}

/// Direct light from a small square emitter onto a facing diffuse plane matches the analytic
/// irradiance of a rectangle (checked at the plane's centre pixel region).
#[test]
fn rectangle_light_irradiance() {
    // light: 2×2 square at height 1, facing down; plane: diffuse ρ = 1 at z = 0
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="2"/></integrator>
            {}
            <shape type="rectangle">
                <transform name="to_world"><scale value="50"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>
            </shape>
            <shape type="rectangle">
                <transform name="to_world"><rotate x="1" angle="180"/><translate z="1"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter>
            </shape>
        </scene>"#,
        // a narrow view of the plane's centre from below the light, through the gap
        r#"<sensor type="perspective">
            <float name="fov" value="1"/>
            <transform name="to_world"><lookat origin="0, 0, 0.5" target="0, 0, 0" up="0, 1, 0"/></transform>
            <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
            <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film>
        </sensor>"#
    );
    let loaded = load(&xml).unwrap();
    let img = &render_scene(&loaded, 4096, 4, None)[0];
    // E = 4 · quad(1, 1) with the per-quadrant formula for a rectangle corner above the point
    let h = 1.0f64;
    let quad = |a: f64, b: f64| {
        let (ra, rb) = ((a * a + h * h).sqrt(), (b * b + h * h).sqrt());
        (a / ra * (b / ra).atan() + b / rb * (a / rb).atan()) / (2.0 * std::f64::consts::PI)
    };
    let radiance = 4.0 * quad(1.0, 1.0); // L = ρ E / π with E = π · (form factor)
    let m = mean(img);
    assert!((m / radiance - 1.0).abs() < 0.01, "{m} vs {radiance}");
}
