//! Every path ends by Russian roulette or `max_depth`; the one safety limit on events is for
//! degenerate cases, and paths cut there are counted and reported, never dropped quietly.

mod common;

use caustica::render::{Budget, Silent};
use caustica::session::RenderSettings;
use common::*;

/// A diffuse wall behind `sheets` parallel `null` sheets (index-matched boundaries of nothing),
/// lit by a sphere light in front of them all, seen at 8².
fn wall_behind_null_sheets(integrator: &str, sheets: usize) -> String {
    let mut stack = String::new();
    for i in 0..sheets {
        let z = -0.5 + i as f32 * 0.9 / sheets as f32;
        stack += &format!(
            r#"<shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="{z}"/></transform><bsdf type="null"/></shape>"#
        );
    }
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            {}
            <shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="-1"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
            {stack}
            <shape type="sphere"><point name="center" x="0.5" y="0.5" z="2"/><float name="radius" value="0.3"/>
                <emitter type="area"><rgb name="radiance" value="10"/></emitter></shape>
        </scene>"#,
        sensor("0, 0, 3", "0, 0, 0", 30.0, 8, 16)
    )
}

/// A hundred null sheets are crossed by the camera paths and shadow rays of the integrators
/// that pass null boundaries (a limit of 64 crossings took the wall as unlit, or the path as
/// ended). `path` does not pass them, as Mitsuba's does not: its shadow rays stop there.
#[test]
fn many_null_boundaries_are_crossed() {
    let plain = mean(
        &render_scene(&load(&wall_behind_null_sheets(r#"<integrator type="path"/>"#, 0)).unwrap(), 16, 1, None)[0],
    );
    assert!(plain > 0.01, "{plain}");
    for integrator in [
        r#"<integrator type="volpath"/>"#,
        r#"<integrator type="sppm"><integer name="photon_count" value="20000"/></integrator>"#,
    ] {
        let s = load(&wall_behind_null_sheets(integrator, 100)).unwrap();
        let m = mean(&render_scene(&s, 16, 1, None)[0]);
        assert!((m / plain - 1.0).abs() < 0.05, "{integrator}: {m} behind the sheets, {plain} without");
    }
}

/// A closed box of white walls and a path tracer whose roulette starts only after a billion
/// bounces: nothing ends its paths but the safety limit, which cuts them, counts them and says
/// so in the render's notes.
#[test]
fn paths_cut_at_the_safety_limit_are_counted_and_reported() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="path"><integer name="rr_depth" value="1000000000"/></integrator>
            {}
            <shape type="cube"><transform name="to_world"><scale value="2"/></transform><boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf></shape>
            <shape type="sphere"><float name="radius" value="0.2"/><bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#,
        sensor("0, 0, 1.5", "0, 0, 0", 30.0, 2, 1)
    );
    let s = load(&xml).unwrap();
    let out = s.render(&RenderSettings { budget: Budget::samples(1), seed: Some(1), threads: None }, &Silent);
    assert_eq!(out.cut_paths, 4, "one cut path per pixel");
    assert!(out.notes.iter().any(|n| n.contains("4 paths reached the safety limit")), "{:?}", out.notes);
    // with Mitsuba's default rr_depth roulette ends every path first
    let s = load(&xml.replace("1000000000", "5")).unwrap();
    let out = s.render(&RenderSettings { budget: Budget::samples(4), seed: Some(1), threads: None }, &Silent);
    assert_eq!(out.cut_paths, 0);
    assert!(out.notes.iter().all(|n| !n.contains("safety limit")));
}
