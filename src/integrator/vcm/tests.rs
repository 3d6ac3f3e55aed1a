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

/// Surface radii shrink as `(i + 1)^((α − 1)/2)`, volume radii as `(i + 1)^((α − 1)/3)`, so
/// that the disc's area and the ball's volume shrink alike.
#[test]
fn radius_shrinks_by_the_iteration_schedule() {
    assert_eq!(iteration_radius(1.0, 0.75, 0), 1.0);
    let r = iteration_radius(1.0, 0.75, 15);
    assert!((r - 16f32.powf(-0.125)).abs() < 1e-6);
    assert_eq!(iteration_radius(0.3, 1.0, 1000), 0.3);
    let radii = MergeRadii::of_iteration(0.5, 0.75, 15);
    assert_eq!(radii.surface, iteration_radius(0.5, 0.75, 15));
    let first = MergeRadii::same(0.5);
    let (area, volume) = (radii.disc_area() / first.disc_area(), radii.ball_volume() / first.ball_volume());
    assert!((area / 16f32.powf(-0.25) - 1.0).abs() < 1e-5 && (volume / area - 1.0).abs() < 1e-5, "{area} {volume}");
}

/// In a dense fog, where a light path stores a vertex at every scattering event, the memory
/// estimate (from a pilot of light paths) covers what a whole iteration's light paths store
/// and splat, and is not more than twice that; the count for surfaces alone (four vertices a
/// path) would be far too low. With beam merges, the estimate covers the beam map too (a
/// record and a position for each vertex in the fog).
#[test]
fn memory_estimate_covers_an_iteration_in_fog() {
    let (without, _) = memory_estimate_covers_an_iteration_in_fog_with(false);
    let (with, beam_map) = memory_estimate_covers_an_iteration_in_fog_with(true);
    assert!(with - without >= beam_map, "the beam map's {beam_map} bytes: estimate {without} → {with}");
}

/// The estimate for the fog scene with or without beam merges, and what a beam map over the
/// vertices traced holds at least.
fn memory_estimate_covers_an_iteration_in_fog_with(beams: bool) -> (f64, f64) {
    let xml = r#"<scene version="3.0.0"><integrator type="vcm">BEAMS</integrator>
        <medium type="homogeneous" id="fog"><rgb name="sigma_t" value="3, 4, 5"/><rgb name="albedo" value="0.95"/></medium>
        <sensor type="perspective"><ref id="fog"/><transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/></transform>
            <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/></film></sensor>
        <shape type="sphere"><float name="radius" value="2"/><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <emitter type="point"><point name="position" x="0.3" y="0.2" z="-0.5"/><ref id="fog"/></emitter></scene>"#;
    let xml = xml.replace("BEAMS", if beams { r#"<boolean name="beam_merging" value="true"/>"# } else { "" });
    let s = Session::load_str(&xml, std::path::Path::new("inline.xml"), &LoadOptions::default()).unwrap();
    let crate::integrator::Integrator::Vcm(cfg) = s.integrator() else { panic!("vcm") };
    let (scene, sensor) = (s.scene(), s.sensor());
    let estimate = memory_estimate(cfg, scene, sensor) as f64;
    let it = Iteration::new(cfg, scene, sensor, 0.0, MergeRadii::same(0.01), None);
    let mut sampler = Sampler::new(sensor.sampler, 7);
    let (mut vertices, mut splats) = (Vec::new(), SplatList::new());
    let n = light_paths(cfg, sensor);
    for j in 0..n {
        light_path::trace(&it, j, &mut sampler, &mut vertices, &mut splats);
    }
    let per_vertex = (std::mem::size_of::<LightVertex>() + std::mem::size_of::<MergeRecord>() + 16) as f64;
    let per_splat = std::mem::size_of::<(crate::math::Vec2, Rgb)>() as f64;
    let mut actual = vertices.len() as f64 * per_vertex + (splats.len() * SAMPLES_PER_PASS as usize) as f64 * per_splat;
    let in_fog = vertices.iter().filter(|v| v.tag.is_in_medium()).count();
    let beam_map = (in_fog * (std::mem::size_of::<MergeRecord>() + 12)) as f64;
    if beams {
        actual += beam_map;
    }
    assert!(vertices.len() as u64 > 8 * n, "{} vertices a path: not a dense fog", vertices.len() as u64 / n);
    assert!(estimate >= actual && estimate < 2.0 * actual, "beams {beams}: estimate {estimate} for {actual} bytes");
    (estimate, beam_map)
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
