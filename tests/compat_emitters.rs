//! Emitters added for compatibility (issue 11): `projector` and `spot` with a `texture`.
//! Loading, parameters and bad values at file:line:col; the images against Mitsuba 3 are in
//! `tests/mitsuba_compat/scenes/projector_spot.xml`.

mod common;

use caustica::light::Emitter;
use caustica::spectral::wavelengths::Wavelengths;
use common::*;

fn with_emitter(emitter: &str) -> String {
    format!(
        r#"<scene version="3.0.0">{}
            <shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="-2"/></transform></shape>
{emitter}
        </scene>"#,
        sensor("0, 0, 5", "0, 0, 0", 40.0, 8, 4)
    )
}

fn fails_at(xml: &str, marker: &str, msg: &str) {
    let line = xml.lines().position(|l| l.contains(marker)).expect("marker in the scene") + 1;
    let e = load(xml).err().unwrap_or_else(|| panic!("loads, but should fail with {msg:?}")).to_string();
    assert!(e.contains(&format!("inline.xml:{line}:")) && e.contains(msg), "expected {msg:?} at line {line}, got: {e}");
}

#[test]
fn projector_parameters_and_bad_values() {
    let xml = with_emitter(
        r#"<emitter type="projector"><float name="fov" value="40"/><float name="scale" value="2"/>
            <texture name="irradiance" type="checkerboard"/></emitter>"#,
    );
    let s = load(&xml).unwrap_or_else(|e| panic!("{e}"));
    let Emitter::Projector(p) = &s.scene().emitters[0] else { panic!() };
    assert_eq!(p.scale, 2.0);
    // straight ahead (uv ½, ½ of a checkerboard: colour0, 0.4), π·scale·t
    let i = p.intensity(caustica::math::Vec3::Z, Wavelengths::RGB);
    assert!((i.r - std::f32::consts::PI * 2.0 * 0.4).abs() < 1e-4, "{i:?}");
    // outside the 40° frustum: nothing
    assert!(p.intensity(caustica::math::Vec3::new(0.5, 0.0, 1.0).normalize(), Wavelengths::RGB).is_black());
    // a constant irradiance, the focal-length default, and fov_axis
    for extra in ["", r#"<float name="fov" value="30"/><string name="fov_axis" value="diagonal"/>"#] {
        let xml = with_emitter(&format!(
            r#"<emitter type="projector"><rgb name="irradiance" value="0.5"/>{extra}</emitter>"#
        ));
        load(&xml).unwrap_or_else(|e| panic!("{e}"));
    }
    for (emitter, marker, msg) in [
        (r#"<emitter type="projector"><float name="fov" value="190"/></emitter>"#, "190", "between 0 and 180"),
        (
            r#"<emitter type="projector"><float name="fov" value="30"/><string name="fov_axis" value="z"/></emitter>"#,
            "fov_axis",
            "fov_axis",
        ),
        (
            r#"<emitter type="projector"><float name="scale" value="-1"/></emitter>"#,
            "value=\"-1\"",
            "'scale' must be non-negative",
        ),
        (
            r#"<emitter type="projector"><string name="focal_length" value="long"/></emitter>"#,
            "long",
            "not a focal length",
        ),
        (
            r#"<emitter type="projector"><bsdf type="diffuse" name="irradiance"/></emitter>"#,
            "irradiance",
            "must be a <texture>",
        ),
    ] {
        fails_at(&with_emitter(emitter), marker, msg);
    }
}

#[test]
fn spot_texture_parameters_and_bad_values() {
    let xml = with_emitter(
        r#"<emitter type="spot"><float name="cutoff_angle" value="30"/><rgb name="intensity" value="2"/>
            <texture name="texture" type="checkerboard"/></emitter>"#,
    );
    let s = load(&xml).unwrap_or_else(|e| panic!("{e}"));
    let Emitter::Spot(l) = &s.scene().emitters[0] else { panic!() };
    assert!(l.texture.is_some());
    // the centre of the cone reads uv (½, ½): the checkerboard's colour0, 0.4
    assert!((l.intensity_factor(caustica::math::Vec3::Z, Wavelengths::RGB).r - 0.4).abs() < 1e-6);
    fails_at(
        &with_emitter(r#"<emitter type="spot"><bsdf type="diffuse" name="texture"/></emitter>"#),
        "texture",
        "must be a <texture>",
    );
}
