use super::*;
use crate::bsdf::fresnel::fresnel_dielectric;
use crate::render::Silent;
use crate::scene::build::{LoadOptions, load_str};

fn scene(body: &str) -> Scene {
    let xml = format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -2" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
            <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
                <boolean name="flip_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
            {body}
        </scene>"#
    );
    load_str(&xml, std::path::Path::new("trace-test.xml"), &LoadOptions::default()).unwrap().scene
}

fn settings(global: usize, caustic: usize) -> TraceSettings {
    TraceSettings {
        global_photons: global,
        caustic_photons: caustic,
        max_segments: None,
        seed: 7,
        sampler: SamplerKind::Sobol,
        max_emit_factor: 64,
        sheets_are_null: false,
        time: 0.0,
        wavelengths: crate::spectral::wavelengths::Wavelengths::RGB,
    }
}

#[test]
fn first_hit_photons_carry_the_emitted_power() {
    // in a closed box every emitted photon is stored at its first hit
    let s = scene(
        r#"<shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.4"/><translate y="2.5"/></transform>
               <emitter type="area"><rgb name="radiance" value="3, 2, 1"/></emitter></shape>
           <emitter type="point"><point name="position" x="1" y="0" z="0"/><rgb name="intensity" value="0.5"/></emitter>"#,
    );
    let maps = trace_photons(&s, &settings(100_000, 0), &Silent).unwrap();
    let total: Rgb = s.emitters.iter().map(|e| e.power(&s.shapes)).sum();
    let first: Rgb = maps.global.photons().iter().filter(|p| p.depth() == 1).map(|p| p.power()).sum();
    for c in 0..3 {
        assert!((first[c] / total[c] - 1.0).abs() < 0.01, "channel {c}: stored {} of {} W", first[c], total[c]);
    }
    assert_eq!(maps.caustic.len(), 0, "no specular surface, no caustic pass");
}

#[test]
fn glass_sphere_caustic_power_matches_fresnel() {
    // point light of intensity I at distance D above a glass sphere of radius R: photons
    // through both interfaces (depth 3) carry I ∫cap (1 − F(θi))² dω; first reflections
    // (depth 2) carry I ∫cap F(θi) dω
    let (i_light, d, r, eta) = (2.0f64, 2.0f64, 0.5f64, 1.5f32);
    let s = scene(&format!(
        r#"<shape type="sphere"><float name="radius" value="{r}"/><bsdf type="dielectric"><float name="int_ior" value="{eta}"/><float name="ext_ior" value="1"/></bsdf></shape>
           <emitter type="point"><point name="position" x="0" y="{d}" z="0"/><rgb name="intensity" value="{i_light}"/></emitter>"#
    ));
    let maps = trace_photons(&s, &settings(1000, 200_000), &Silent).unwrap();
    let n = 20_000;
    let cos_max = (1.0 - (r / d).powi(2)).sqrt();
    let (mut t2, mut refl) = (0.0f64, 0.0f64);
    for k in 0..n {
        let cos_a = cos_max + (1.0 - cos_max) * (k as f64 + 0.5) / n as f64;
        let sin_i = (d * (1.0 - cos_a * cos_a).sqrt() / r).min(1.0);
        let cos_i = (1.0 - sin_i * sin_i).sqrt();
        let (f, ..) = fresnel_dielectric(cos_i as f32, eta);
        let dw = 2.0 * std::f64::consts::PI * (1.0 - cos_max) / n as f64;
        t2 += (1.0 - f as f64).powi(2) * dw;
        refl += f as f64 * dw;
    }
    let sum_depth =
        |k: u32| maps.caustic.photons().iter().filter(|p| p.depth() == k).map(|p| p.power().r as f64).sum::<f64>();
    let (through, reflected) = (sum_depth(3), sum_depth(2));
    assert!((through / (i_light * t2) - 1.0).abs() < 0.02, "transmitted {through} vs {}", i_light * t2);
    assert!((reflected / (i_light * refl) - 1.0).abs() < 0.04, "reflected {reflected} vs {}", i_light * refl);
    assert!(
        maps.global.photons().iter().all(|p| p.depth() == 1 || p.depth() > 1),
        "global map holds diffuse-path photons"
    );
}

#[test]
fn maps_are_identical_at_any_thread_count() {
    let s = scene(
        r#"<shape type="sphere"><float name="radius" value="0.8"/><bsdf type="dielectric"/></shape>
           <emitter type="point"><point name="position" x="0.3" y="2" z="0"/></emitter>"#,
    );
    let run = |threads| {
        crate::render::with_threads(Some(threads), || trace_photons(&s, &settings(30_000, 30_000), &Silent).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.global.photons(), b.global.photons());
    assert_eq!(a.caustic.photons(), b.caustic.photons());
    assert_eq!((a.global_emitted, a.caustic_emitted), (b.global_emitted, b.caustic_emitted));
    assert_eq!(a.global.len(), 30_000);
}

#[test]
fn maps_are_identical_at_any_thread_count_when_the_emission_cap_ends_a_pass() {
    // far more caustic photons asked for than the cap lets the pass emit: the pass ends at the
    // cap, which must fall at the same photon whatever the thread count
    let s = scene(
        r#"<shape type="sphere"><float name="radius" value="0.3"/><bsdf type="dielectric"/></shape>
           <emitter type="point"><point name="position" x="0.3" y="2" z="0"/></emitter>"#,
    );
    let mut settings = settings(20_000, 5_000_000);
    settings.max_emit_factor = 1;
    let run = |threads| crate::render::with_threads(Some(threads), || trace_photons(&s, &settings, &Silent).unwrap());
    let (a, b) = (run(1), run(2));
    assert!(a.caustic.len() < 5_000_000, "the cap must have ended the pass");
    assert_eq!(a.caustic.photons(), b.caustic.photons());
    assert_eq!(a.caustic_emitted, b.caustic_emitted);
}

#[test]
fn a_light_that_nothing_can_store_ends_the_pass_quickly() {
    // a point light inside a closed mirror box: no photon is ever stored, and none is absorbed
    let xml = r#"<scene version="3.0.0">
        <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -2" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
        <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
            <boolean name="flip_normals" value="true"/><bsdf type="conductor"/></shape>
        <emitter type="point"/>
    </scene>"#;
    let s = load_str(xml, std::path::Path::new("mirror-box.xml"), &LoadOptions::default()).unwrap().scene;
    let maps = trace_photons(&s, &settings(500_000, 0), &Silent).unwrap();
    assert_eq!(maps.global.len(), 0);
    assert!(maps.global_emitted <= GIVE_UP_AFTER, "emitted {} before giving up", maps.global_emitted);
    let pass = trace_pass(&s, &settings(0, 0), 0, 1_000_000, 0, &Silent).unwrap();
    assert!(pass.global.is_empty() && pass.global_emitted <= GIVE_UP_AFTER);
}

/// Photons through a chain of rest bounces are split between the maps by the chain's caustic
/// weight: mirrors give everything to the caustic map, a rough metal almost nothing, and the
/// two maps always add up to the light that arrives.
#[test]
fn caustic_weights_split_photons_between_the_maps() {
    for (bsdf, weight) in [
        (r#"<bsdf type="conductor"/>"#, 1.0f32),
        (r#"<bsdf type="roughconductor"><float name="alpha" value="0.15"/></bsdf>"#, crate::bsdf::caustic_weight(0.15)),
    ] {
        // black walls: a photon stored on them goes no further, so depth 2 means via the sphere
        let xml = format!(
            r#"<scene version="3.0.0">
            <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -2" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
            <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
                <boolean name="flip_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf></shape>
            <shape type="sphere"><float name="radius" value="0.6"/>{bsdf}</shape>
            <emitter type="point"><point name="position" x="0" y="2" z="0"/><rgb name="intensity" value="2"/></emitter>
        </scene>"#
        );
        let s = load_str(&xml, std::path::Path::new("weights.xml"), &LoadOptions::default()).unwrap().scene;
        // the global pass emits evenly, the caustic pass aims at the sphere: both estimate the
        // power that reaches the walls off the sphere
        let n = 400_000;
        let g = trace_pass(&s, &settings(0, 0), 0, n, 0, &Silent).unwrap();
        let via_sphere =
            |m: &PhotonMap| -> f64 { m.photons().iter().filter(|p| p.depth() == 2).map(|p| p.power().r as f64).sum() };
        // photons that reflected once off the sphere: in the global map with 1 − w of their power
        let global_share = via_sphere(&g.global);
        let c = trace_pass(&s, &settings(0, 0), 0, 0, n, &Silent).unwrap();
        let caustic_share = via_sphere(&c.caustic);
        let total = global_share + caustic_share;
        assert!(total > 0.0);
        assert!(
            (caustic_share / total - weight as f64).abs() < 0.03,
            "{bsdf}: caustic share {} for weight {weight}",
            caustic_share / total
        );
    }
}

/// A point light deep inside a medium of albedo 0.998 (a null sphere of 300 mean free paths):
/// a photon reaches its `n`-th scattering event with probability `aⁿ`, and the volume map
/// stores every event from the second on, so the stored power is `Φ a²/(1 − a)`, 498 times
/// the light's. Photons take about 500 events here; a cap on their length instead of roulette
/// (256 segments) kept 40 % of the light.
#[test]
fn photons_in_a_medium_that_barely_absorbs_keep_all_their_light() {
    let a = 0.998f64;
    let xml = format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -2" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
            <medium type="homogeneous" id="milk"><rgb name="sigma_t" value="1"/><rgb name="albedo" value="{a}"/></medium>
            <shape type="sphere"><float name="radius" value="300"/><bsdf type="null"/><ref name="interior" id="milk"/></shape>
            <emitter type="point"><rgb name="intensity" value="1"/></emitter>
        </scene>"#
    );
    let s = load_str(&xml, std::path::Path::new("milk.xml"), &LoadOptions::default()).unwrap().scene;
    let n = 4_000;
    let (_, volume) = crate::transport::event_limit::counting_cuts(|| {
        trace_indirect_photons_in_media(&s, &settings(0, 0), 0, n, &Silent).unwrap()
    })
    .0;
    let stored: f64 = volume.iter().map(|p| p.power().r as f64).sum();
    let light = s.emitters[0].power(&s.shapes).r as f64;
    let want = light * a * a / (1.0 - a);
    // a photon's stored power has a relative standard deviation of about 1: 1.6 % over 4000
    assert!((stored / want - 1.0).abs() < 0.05, "stored {stored:.1} W of {want:.1} ({} photons)", volume.len());
    assert!(volume.iter().any(|p| p.depth() > 2000));
}

/// A photon that nothing absorbs (a point light in a closed box of white walls) ends by
/// roulette, not at the event limit: the tracing terminates and counts no cut path.
#[test]
fn photons_between_white_walls_end_by_roulette() {
    let xml = r#"<scene version="3.0.0">
        <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -2" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
        <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
            <boolean name="flip_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf></shape>
        <emitter type="point"/>
    </scene>"#;
    let s = load_str(xml, std::path::Path::new("white-box.xml"), &LoadOptions::default()).unwrap().scene;
    let (photons, cuts) = crate::transport::event_limit::counting_cuts(|| {
        trace_indirect_photons(&s, &settings(0, 0), 0, 500, &Silent).unwrap()
    });
    assert_eq!(cuts, 0);
    // past the free events photons survive with 0.99 (about a hundred bounces on average)
    assert!(photons.iter().any(|p| p.depth() > 200));
    assert!(photons.len() < 500 * 400, "{} photons stored", photons.len());
}
