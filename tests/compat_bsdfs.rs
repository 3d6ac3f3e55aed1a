//! Wrapping and textured BSDFs added for compatibility (issue 11): `mask`, `blendbsdf`,
//! `normalmap`, textured roughness. Loading, parameters and bad values (each error at its
//! file:line:col), and renders whose expected values are known. Comparisons against Mitsuba 3
//! itself are in `tests/mitsuba_compat/`.

mod common;

use caustica::bsdf::Bsdf;
use common::*;

/// A scene around one BSDF given as XML.
fn with_bsdf(bsdf: &str) -> String {
    format!(
        r#"<scene version="3.0.0">{}
            <emitter type="point"><point name="position" value="0, 3, 3"/><rgb name="intensity" value="10"/></emitter>
            <shape type="sphere">
{bsdf}
            </shape>
        </scene>"#,
        sensor("0, 1, 5", "0, 0, 0", 40.0, 8, 4)
    )
}

/// Loading `xml` fails at the line holding `marker` (its first occurrence) with `msg`.
fn fails_at(xml: &str, marker: &str, msg: &str) {
    let line = xml.lines().position(|l| l.contains(marker)).expect("marker in the scene") + 1;
    let e = load(xml).err().unwrap_or_else(|| panic!("loads, but should fail with {msg:?}")).to_string();
    assert!(e.contains(&format!("inline.xml:{line}:")) && e.contains(msg), "expected {msg:?} at line {line}, got: {e}");
}

fn bsdf_of(xml: &str) -> Bsdf {
    let s = load(xml).unwrap_or_else(|e| panic!("{e}"));
    let scene = s.scene();
    scene.bsdfs[scene.shapes[0].bsdf as usize].clone()
}

#[test]
fn mask_parameters_and_bad_values() {
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="mask"><float name="opacity" value="0.3"/><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></bsdf>"#,
    ));
    let Bsdf::Mask(m) = &b else { panic!("{b:?}") };
    assert!((m.opacity_at(caustica::texture::TexPoint::ZERO) - 0.3).abs() < 1e-6);
    assert!(matches!(*m.nested, Bsdf::TwoSided(..)));
    // Mitsuba's default opacity is 0.5; a texture is accepted
    let b = bsdf_of(&with_bsdf(r#"<bsdf type="mask"><bsdf type="diffuse"/></bsdf>"#));
    assert_eq!(b.opacity(caustica::texture::TexPoint::ZERO, caustica::math::Vec3::Z), Some(0.5));
    bsdf_of(&with_bsdf(
        r#"<bsdf type="mask"><texture name="opacity" type="checkerboard"/><bsdf type="diffuse"/></bsdf>"#,
    ));
    // a twosided mask
    let b = bsdf_of(&with_bsdf(r#"<bsdf type="twosided"><bsdf type="mask"><bsdf type="diffuse"/></bsdf></bsdf>"#));
    assert!(b.has_mask());
    for (bsdf, marker, msg) in [
        (r#"<bsdf type="mask"><float name="opacity" value="0.3"/></bsdf>"#, "type=\"mask\"", "exactly one nested BSDF"),
        (
            r#"<bsdf type="mask"><bsdf type="diffuse"/>
                <bsdf type="conductor"/></bsdf>"#,
            "type=\"mask\"",
            "found 2",
        ),
        (
            r#"<bsdf type="mask"><bsdf type="mask"><bsdf type="diffuse"/></bsdf></bsdf>"#,
            "type=\"mask\"",
            "cannot nest another mask",
        ),
        (
            r#"<bsdf type="mask"><float name="opacty" value="0.3"/><bsdf type="diffuse"/></bsdf>"#,
            "opacty",
            "no parameter 'opacty'",
        ),
        (r#"<bsdf type="mask"><string name="opacity" value="half"/><bsdf type="diffuse"/></bsdf>"#, "half", "opacity"),
        (
            r#"<bsdf type="blendbsdf"><float name="weight" value="0.5"/><bsdf type="mask"><bsdf type="diffuse"/></bsdf><bsdf type="diffuse"/></bsdf>"#,
            "blendbsdf",
            "inside 'blendbsdf' is not supported",
        ),
    ] {
        fails_at(&with_bsdf(bsdf), marker, msg);
    }
    // an emitting shape cannot be masked
    let xml = with_bsdf(
        r#"<bsdf type="mask"><bsdf type="diffuse"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter>"#,
    );
    fails_at(&xml, "type=\"area\"", "cannot have a 'mask'");
}

#[test]
fn blendbsdf_parameters_and_bad_values() {
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="blendbsdf"><float name="weight" value="0.25"/><bsdf type="diffuse"/><bsdf type="roughconductor"/></bsdf>"#,
    ));
    let Bsdf::Blend(bl) = &b else { panic!("{b:?}") };
    assert!((bl.weight_at(caustica::texture::TexPoint::ZERO) - 0.25).abs() < 1e-6);
    assert!(matches!(bl.bsdfs[1], Bsdf::RoughConductor(_)));
    bsdf_of(&with_bsdf(
        r#"<bsdf type="blendbsdf"><texture name="weight" type="checkerboard"/><bsdf type="diffuse"/><bsdf type="plastic"/></bsdf>"#,
    ));
    for (bsdf, marker, msg) in [
        (
            r#"<bsdf type="blendbsdf"><bsdf type="diffuse"/><bsdf type="diffuse"/></bsdf>"#,
            "blendbsdf",
            "needs a 'weight'",
        ),
        (
            r#"<bsdf type="blendbsdf"><float name="weight" value="0.5"/><bsdf type="diffuse"/></bsdf>"#,
            "blendbsdf",
            "exactly two nested BSDFs, found 1",
        ),
        (
            r#"<bsdf type="blendbsdf"><float name="weight" value="1.5"/><bsdf type="diffuse"/><bsdf type="diffuse"/></bsdf>"#,
            "1.5",
            "'weight' must be in [0, 1]",
        ),
    ] {
        fails_at(&with_bsdf(bsdf), marker, msg);
    }
}

#[test]
fn normalmap_and_textured_roughness_parameters_and_bad_values() {
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="normalmap"><texture name="normalmap" type="rawconstant"><vector name="value" value="0.6, 0.5, 0.9"/></texture>
            <bsdf type="roughplastic"/></bsdf>"#,
    ));
    let Bsdf::NormalMap(n) = &b else { panic!("{b:?}") };
    let f = n.frame(caustica::texture::TexPoint::ZERO, caustica::math::Vec3::Z);
    let expect = caustica::math::Vec3::new(0.2, 0.0, 0.8).normalize();
    assert!((f.z - expect).length() < 1e-5, "{:?}", f.z);
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="roughconductor"><texture name="alpha" type="checkerboard"><float name="color0" value="0.05"/><float name="color1" value="0.4"/></texture></bsdf>"#,
    ));
    let Bsdf::RoughConductor(c) = &b else { panic!("{b:?}") };
    assert!(c.alpha_texture.is_some() && (c.distribution.alpha_u - 0.225).abs() < 1e-4);
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="roughdielectric"><float name="alpha_u" value="0.1"/><texture name="alpha_v" type="checkerboard"/></bsdf>"#,
    ));
    let Bsdf::RoughDielectric(d) = &b else { panic!("{b:?}") };
    assert!(d.alpha_texture.is_some() && (d.distribution.alpha_u - 0.1).abs() < 1e-6);
    for (bsdf, marker, msg) in [
        (
            r#"<bsdf type="normalmap"><bsdf type="diffuse"/></bsdf>"#,
            "normalmap",
            "needs a <texture name=\"normalmap\">",
        ),
        (
            r#"<bsdf type="normalmap"><texture name="normalmap" type="checkerboard"/></bsdf>"#,
            "normalmap",
            "exactly one nested BSDF, found 0",
        ),
        (
            r#"<bsdf type="roughconductor"><float name="alpha_u" value="-0.1"/><texture name="alpha_v" type="checkerboard"/></bsdf>"#,
            "-0.1",
            "'alpha_u' must not be negative",
        ),
    ] {
        fails_at(&with_bsdf(bsdf), marker, msg);
    }
}

/// A floor under a point light (a camera above it looking down), seen through a `veil` mask
/// just in front of the camera (opacity 0.3) and shaded by a `shade` mask between the light
/// and the floor (opacity 0.25): the floor's image is 0.7 × 0.75 of the unmasked one, for
/// every integrator, with max_depth 2 (masks passed do not count as bounces).
fn masked_floor(integrator: &str, veil: bool, shade: bool) -> String {
    let mask = |opacity: f32, to_world: &str| {
        format!(
            r#"<shape type="rectangle"><transform name="to_world">{to_world}</transform>
                <bsdf type="mask"><float name="opacity" value="{opacity}"/>
                    <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf></bsdf></bsdf></shape>"#
        )
    };
    let veil = if veil {
        mask(0.3, r#"<scale value="0.2"/><rotate x="1" angle="90"/><translate y="1.4"/>"#)
    } else {
        String::new()
    };
    let shade = if shade {
        mask(0.25, r#"<scale value="6"/><rotate x="1" angle="90"/><translate y="2.2"/>"#)
    } else {
        String::new()
    };
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            <sensor type="perspective"><float name="fov" value="30"/>
                <transform name="to_world"><lookat origin="0, 1.5, 0" target="0, 0, 0" up="0, 0, -1"/></transform>
                <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
                <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
            </sensor>
            <emitter type="point"><point name="position" value="2, 3, 0"/><rgb name="intensity" value="20"/></emitter>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></shape>
            {veil}{shade}
        </scene>"#
    )
}

#[test]
fn masks_pass_camera_rays_shadow_rays_and_photons_without_a_bounce() {
    let depth = r#"<integer name="max_depth" value="2"/>"#;
    for integrator in [
        format!(r#"<integrator type="path">{depth}</integrator>"#),
        format!(
            r#"<integrator type="photonmapper">{depth}<integer name="photons_per_pass" value="20000"/><integer name="caustic_photons_per_pass" value="20000"/></integrator>"#
        ),
        format!(r#"<integrator type="sppm">{depth}<integer name="photon_count" value="20000"/></integrator>"#),
        format!(r#"<integrator type="ptracer">{depth}</integrator>"#),
    ] {
        // the light tracer's image of a point-lit floor is noisier
        let spp = if integrator.contains("ptracer") { 1024 } else { 64 };
        let render = |veil, shade| {
            let s = load(&masked_floor(&integrator, veil, shade)).unwrap_or_else(|e| panic!("{e}"));
            (0..4).map(|seed| mean(&render_scene(&s, spp, seed, None)[0])).sum::<f64>() / 4.0
        };
        let open = render(false, false);
        assert!(open > 0.0, "{integrator}: black floor");
        for (veil, shade, expect) in [(true, false, 0.7), (false, true, 0.75), (true, true, 0.525)] {
            let r = render(veil, shade) / open;
            assert!(
                (r - expect).abs() < 0.03 * expect,
                "{integrator} veil {veil} shade {shade}: ratio {r:.4}, expected {expect}"
            );
        }
    }
}

#[test]
fn principled_parameters_and_bad_values() {
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="principled"><rgb name="base_color" value="0.2, 0.8, 0.1"/><float name="specular" value="0.7"/>
            <texture name="metallic" type="checkerboard"><float name="color0" value="0.7"/><float name="color1" value="0.1"/></texture>
            <float name="clearcoat" value="0.5"/><float name="spec_trans" value="0.3"/></bsdf>"#,
    ));
    let Bsdf::Principled(p) = &b else { panic!("{b:?}") };
    // Mitsuba: eta = 2 / (1 - sqrt(0.08 specular)) - 1
    assert!((p.eta - (2.0 / (1.0 - (0.08f32 * 0.7).sqrt()) - 1.0)).abs() < 1e-5, "{}", p.eta);
    assert!(matches!(p.metallic, caustica::texture::Texture::Checkerboard { .. }));
    assert!(b.lobes().transmission && b.lobes().diffuse && b.lobes().glossy);
    // defaults: specular 0.5; eta 1 with transmission is moved off 1, as Mitsuba does
    let Bsdf::Principled(p) = bsdf_of(&with_bsdf(r#"<bsdf type="principled"/>"#)) else { panic!() };
    assert!((p.eta - 1.5).abs() < 1e-5);
    let Bsdf::Principled(p) = bsdf_of(&with_bsdf(
        r#"<bsdf type="principled"><float name="eta" value="1"/><float name="spec_trans" value="1"/></bsdf>"#,
    )) else {
        panic!()
    };
    assert_eq!(p.eta, 1.001);
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="principledthin"><float name="diff_trans" value="1.2"/><float name="eta" value="1.33"/></bsdf>"#,
    ));
    assert!(matches!(b, Bsdf::PrincipledThin(_)) && b.lobes().transmission);
    for (bsdf, marker, msg) in [
        (
            r#"<bsdf type="principled"><float name="eta" value="1.5"/>
                <float name="specular" value="0.5"/></bsdf>"#,
            "name=\"specular\"",
            "'eta' or 'specular', not both",
        ),
        (r#"<bsdf type="principled"><float name="eta" value="-1.5"/></bsdf>"#, "name=\"eta\"", "positive"),
        (r#"<bsdf type="principled"><float name="specular" value="20"/></bsdf>"#, "name=\"specular\"", "12.5"),
        (r#"<bsdf type="principledthin"><float name="eta" value="0"/></bsdf>"#, "name=\"eta\"", "positive"),
        (r#"<bsdf type="principled"><float name="metalic" value="0.5"/></bsdf>"#, "metalic", "metalic"),
        (
            r#"<bsdf type="principled"><float name="clearcoat_sampling_rate" value="-1"/></bsdf>"#,
            "clearcoat_sampling_rate",
            "non-negative",
        ),
    ] {
        fails_at(&with_bsdf(bsdf), marker, msg);
    }
}

#[test]
fn mesh_attribute_parameters_and_bad_values() {
    let scene = |tex: &str| {
        format!(
            r#"<scene version="3.0.0">{}
            <emitter type="constant"/>
            {tex}
            <shape type="cube"><bsdf type="diffuse"><ref name="reflectance" id="t"/></bsdf></shape>
        </scene>"#,
            sensor("0, 1, 5", "0, 0, 0", 40.0, 8, 4)
        )
    };
    for (tex, marker, msg) in [
        (
            r#"<texture type="mesh_attribute" id="t"><string name="name" value="vertex_color"/></texture>"#,
            "mesh_attribute",
            "no mesh has the attribute 'vertex_color'",
        ),
        (
            r#"<texture type="mesh_attribute" id="t"><string name="name" value="color"/></texture>"#,
            "name=\"name\"",
            "must start with 'vertex_' or 'face_'",
        ),
        (r#"<texture type="mesh_attribute" id="t"/>"#, "mesh_attribute", "needs a 'name'"),
    ] {
        fails_at(&scene(tex), marker, msg);
    }
    // where a BSDF is built from the texture's mean, a mesh attribute is refused
    let plastic = format!(
        r#"<scene version="3.0.0">{}
            <texture type="mesh_attribute" id="t"><string name="name" value="vertex_color"/></texture>
            <shape type="cube"><bsdf type="plastic"><ref name="diffuse_reflectance" id="t"/></bsdf></shape>
        </scene>"#,
        sensor("0, 1, 5", "0, 0, 0", 40.0, 8, 4)
    );
    let e = load(&plastic).err().expect("refused").to_string();
    assert!(e.contains("'mesh_attribute' as 'diffuse_reflectance' is not supported"), "{e}");
}

#[test]
fn bumpmap_parameters_and_bad_values() {
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="bumpmap"><texture type="checkerboard" name="anything"/><float name="scale" value="0.3"/>
            <bsdf type="roughplastic"/></bsdf>"#,
    ));
    let Bsdf::NormalMap(n) = &b else { panic!("{b:?}") };
    assert!(matches!(n.normals, caustica::bsdf::Perturbation::Bump { scale, .. } if scale == 0.3));
    assert!(n.flip_invalid_normals && n.use_shadowing_function);
    assert!(b.bump(caustica::math::Vec3::Z).is_some());
    // found through twosided and mask, where hits are completed
    let b = bsdf_of(&with_bsdf(
        r#"<bsdf type="twosided"><bsdf type="bumpmap"><texture type="checkerboard"/><bsdf type="diffuse"/></bsdf></bsdf>"#,
    ));
    assert!(b.bump(-caustica::math::Vec3::Z).is_some());
    for (bsdf, marker, msg) in [
        (r#"<bsdf type="bumpmap"><bsdf type="diffuse"/></bsdf>"#, "type=\"bumpmap\"", "exactly one nested <texture>"),
        (
            r#"<bsdf type="bumpmap"><texture type="checkerboard"/></bsdf>"#,
            "type=\"bumpmap\"",
            "exactly one nested BSDF",
        ),
        (
            r#"<bsdf type="blendbsdf"><float name="weight" value="0.5"/><bsdf type="diffuse"/>
                <bsdf type="bumpmap"><texture type="checkerboard"/><bsdf type="diffuse"/></bsdf></bsdf>"#,
            "type=\"blendbsdf\"",
            "a 'bumpmap' inside 'blendbsdf' is not supported",
        ),
        (
            r#"<bsdf type="bumpmap"><texture type="checkerboard"/><float name="scale" value="nan"/>
                <bsdf type="diffuse"/></bsdf>"#,
            "name=\"scale\"",
            "finite",
        ),
    ] {
        fails_at(&with_bsdf(bsdf), marker, msg);
    }
}

/// Mitsuba 0.6's `phong` in its own syntax (camel-case names), its defaults, and its errors.
#[test]
fn phong_loads_in_mitsuba_06_syntax() {
    let scene = |bsdf: &str| {
        format!(
            r#"<scene version="0.6.0">{}
                <shape type="sphere">{bsdf}</shape><emitter type="constant"/></scene>"#,
            sensor("0, 1, 5", "0, 0, 0", 40.0, 8, 4)
        )
    };
    let b = bsdf_of(&scene(
        r#"<bsdf type="phong"><spectrum name="diffuseReflectance" value="0.3"/><rgb name="specularReflectance" value="0.6, 0.5, 0.4"/><float name="exponent" value="120"/></bsdf>"#,
    ));
    let Bsdf::Phong(p) = b else { panic!("{b:?}") };
    assert_eq!(p.diffuse_reflectance.constant().map(|c| c.g), Some(0.3));
    assert_eq!(p.specular_reflectance.constant().map(|c| (c.r, c.b)), Some((0.6, 0.4)));
    assert_eq!(p.exponent.constant().map(|c| c.r), Some(120.0));
    let Bsdf::Phong(d) = bsdf_of(&scene(r#"<bsdf type="phong"/>"#)) else { panic!() };
    assert_eq!(
        (
            d.diffuse_reflectance.constant().unwrap().r,
            d.specular_reflectance.constant().unwrap().r,
            d.exponent.constant().unwrap().r
        ),
        (0.5, 0.2, 30.0)
    );
    fails_at(&scene(r#"<bsdf type="phong"><float name="exponent" value="-2"/></bsdf>"#), "phong", "exponent");
    fails_at(&scene(r#"<bsdf type="phong"><float name="shininess" value="2"/></bsdf>"#), "shininess", "shininess");
    // more light out than in is Mitsuba's choice to allow, with a warning here
    let s = load(&scene(r#"<bsdf type="phong"><float name="diffuseReflectance" value="0.8"/><float name="specularReflectance" value="0.8"/></bsdf>"#)).unwrap();
    assert!(s.warnings().any(|w| w.message.contains("exceeds 1")));
}

/// A glossy Phong floor under a point light: the path tracer and the light tracer (which
/// samples the BSDF in the other direction) agree.
#[test]
fn phong_renders_alike_from_both_ends() {
    let xml = format!(
        r#"<scene version="3.0.0">{}
            <emitter type="point"><point name="position" value="0.5, 2, 1"/><rgb name="intensity" value="8"/></emitter>
            <shape type="rectangle"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
                <bsdf type="phong"><rgb name="diffuse_reflectance" value="0.3"/><rgb name="specular_reflectance" value="0.5"/>
                <float name="exponent" value="20"/></bsdf></shape>
        </scene>"#,
        sensor("0, 1.5, 3", "0, 0, 0", 50.0, 24, 64)
    );
    let mut s = load(&xml).unwrap();
    s.set_integrator("path").unwrap();
    let path = render_scene(&s, 64, 1, None);
    s.set_integrator("ptracer").unwrap();
    let light = render_scene(&s, 64, 2, None);
    let (a, b) = (mean(&path[0]), mean(&light[0]));
    assert!(a > 0.01 && (a / b - 1.0).abs() < 0.02, "path {a} vs light tracer {b}");
}

/// Dispersive indices of refraction (issue 25's forms) load in RGB transport with their index
/// at 550 nm and a warning that says so; bad ones are errors at their place.
#[test]
fn dispersive_indices_render_at_550_nm_with_a_warning() {
    let glass = |ior: &str| with_bsdf(&format!(r#"<bsdf type="dielectric">{ior}</bsdf>"#));
    let eta_of = |xml: &str| {
        let s = load(xml).unwrap_or_else(|e| panic!("{e}"));
        let warned = s.warnings().any(|w| w.message.contains("dispersive") && w.message.contains("550 nm"));
        let scene = s.scene();
        match &scene.bsdfs[scene.shapes[0].bsdf as usize] {
            Bsdf::Dielectric(d) => (d.eta, warned),
            b => panic!("{b:?}"),
        }
    };
    let air = 1.000_277f32;
    let (eta, warned) =
        eta_of(&glass(r#"<spectrum name="int_ior" value="400:1.5308, 500:1.5214, 600:1.5163, 700:1.5131"/>"#));
    assert!((eta - 1.51885 / air).abs() < 1e-5 && warned, "{eta}");
    let (eta, warned) = eta_of(&glass(r#"<string name="int_ior" value="glass-BK7"/>"#));
    assert!((eta - 1.51852 / air).abs() < 2e-4 && warned, "{eta}");
    let (eta, warned) = eta_of(&glass(r#"<string name="int_ior" value="abbe: 1.7, 30"/>"#));
    assert!(eta > 1.69 && eta < 1.71 && warned, "{eta}");
    // Mitsuba's names stay constant, without a warning
    let (eta, warned) = eta_of(&glass(r#"<string name="int_ior" value="bk7"/>"#));
    assert!((eta - 1.5046 / air).abs() < 1e-5 && !warned);
    fails_at(&glass(r#"<string name="int_ior" value="glass-unobtainium"/>"#), "unobtainium", "unknown glass");
    fails_at(&glass(r#"<string name="int_ior" value="cauchy: 1.5"/>"#), "cauchy", "Cauchy");
}
