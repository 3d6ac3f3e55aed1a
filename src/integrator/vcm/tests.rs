use super::*;
use crate::scene::build::LoadOptions;
use crate::session::Session;

fn session(scale: f32, res: u32) -> Session {
    let xml = format!(
        r#"<scene version="3.0.0"><integrator type="vcm"/>
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, {z}" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>
            <shape type="rectangle"><transform name="to_world"><scale value="{s}"/></transform><bsdf type="diffuse"/></shape>
            <shape type="sphere"><point name="center" x="0" y="{y}" z="0"/><float name="radius" value="{r}"/>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape></scene>"#,
        z = 4.0 * scale,
        s = 10.0 * scale,
        y = 100.0 * scale,
        r = scale
    );
    Session::load_str(&xml, std::path::Path::new("inline.xml"), &LoadOptions::default()).unwrap()
}

/// The default starting radius is a pixel's footprint where the camera looks: it follows the
/// view, not the scene's extent (here a distant light makes the scene's bounds 25 times the
/// view), scales with the scene and halves when the resolution doubles.
#[test]
fn default_radius_follows_the_pixel_footprint() {
    let cfg = VcmConfig::default();
    let r = |scale, res| {
        let s = session(scale, res);
        start_radius(&cfg, s.scene(), s.sensor())
    };
    let base = r(1.0, 64);
    // footprint of a 40° view over 64 pixels at distance 4, times the default 1
    let expected = 4.0 * 2.0 * (20f32.to_radians()).tan() / 64.0;
    assert!((base / expected - 1.0).abs() < 0.02, "{base} vs {expected}");
    assert!((r(10.0, 64) / base - 10.0).abs() < 0.1);
    assert!((r(1.0, 128) / base - 0.5).abs() < 0.01);
    let factor = VcmConfig { radius: StartRadius::SceneFactor(0.01), ..VcmConfig::default() };
    let s = session(1.0, 64);
    assert!(start_radius(&factor, s.scene(), s.sensor()) > 0.5, "relative to the scene's extent");
}

#[test]
fn radius_shrinks_by_the_iteration_schedule() {
    assert_eq!(iteration_radius(1.0, 0.75, 0), 1.0);
    let r = iteration_radius(1.0, 0.75, 15);
    assert!((r - 16f32.powf(-0.125)).abs() < 1e-6);
    assert_eq!(iteration_radius(0.3, 1.0, 1000), 0.3);
}

#[test]
fn weights_of_overflowed_sums_are_zero() {
    assert_eq!(mis::weight(f32::INFINITY), 0.0);
    assert_eq!(mis::weight(f32::NAN), 0.0);
    assert_eq!(mis::weight(1.0), 0.5);
}

mod partition;

/// A light vertex's tag keeps its depth and its hero flag apart, up to the deepest path the
/// event limit lets through; the hero weight counts the hero three times and drops the rest.
#[test]
fn vertex_tags_keep_depth_and_hero_flag() {
    let deepest = crate::transport::event_limit::EVENT_LIMIT + 1;
    for depth in [0, 1, 7, 65_535, deepest] {
        for hero in [false, true] {
            let t = VertexTag::new(depth, hero);
            assert_eq!((t.depth(), t.hero_only()), (depth, hero));
        }
    }
    assert_eq!(hero_weight(false), Rgb::WHITE);
    assert_eq!(hero_weight(true), Rgb::new(N_WAVELENGTHS as f32, 0.0, 0.0));
}
