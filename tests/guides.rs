//! The denoising guides (`albedo`, `normal`) from every integrator: a diffuse wall's albedo is
//! its reflectance and its normal faces the camera, a mirror shows the albedo of what it
//! reflects times its own, a fog's albedo is its scattering albedo with the reversed ray as
//! normal; asking for guides never changes the image.

mod common;

use caustica::image_io::Image;
use caustica::math::Rgb;
use caustica::render::{Budget, Silent};
use caustica::session::{RenderSettings, Session};
use common::{load, sensor};

const INTEGRATORS: [&str; 6] = ["path", "direct", "volpath", "photonmapper", "sppm", "ptracer"];

/// A wall of reflectance (0.3, 0.5, 0.7) at z = 0 facing a camera at z = 4, under a light.
fn wall(extra: &str, medium_in_camera: bool) -> String {
    let cam = sensor("0, 0, 4", "0, 0, 0", 30.0, 12, 4);
    let cam = if medium_in_camera { cam.replace("</sensor>", "<ref id=\"fog\"/></sensor>") } else { cam };
    format!(
        r#"<scene version="3.0.0">{extra}{cam}
        <shape type="rectangle"><transform name="to_world"><scale value="10"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.5, 0.7"/></bsdf></shape>
        <shape type="sphere"><point name="center" x="0" y="0" z="6"/><float name="radius" value="0.5"/>
            <emitter type="area"><rgb name="radiance" value="10"/></emitter></shape>
        </scene>"#
    )
}

fn render(s: &Session, spp: u32) -> caustica::render::RenderOutput {
    s.render(&RenderSettings { budget: Budget::samples(spp), seed: Some(3), threads: Some(2) }, &Silent)
}

fn layer(out: &caustica::render::RenderOutput, name: &str) -> Image {
    let i = out.layer_names.iter().position(|n| *n == name).unwrap_or_else(|| panic!("no {name} layer"));
    out.layer(i)
}

fn mean(img: &Image) -> Rgb {
    let n = img.pixels.len() as f32;
    img.pixels.iter().fold(Rgb::BLACK, |a, p| a + *p) / n
}

fn session(xml: &str, integrator: &str) -> Session {
    let mut s = load(xml).unwrap();
    s.set_integrator(integrator).unwrap();
    if integrator == "sppm" {
        s.set_param("photon_count", "2000").unwrap();
    }
    if integrator == "photonmapper" {
        s.set_param("photons_per_pass", "2000").unwrap();
        s.set_param("caustic_photons_per_pass", "2000").unwrap();
    }
    s
}

#[test]
fn a_diffuse_walls_guides_are_its_reflectance_and_normal_in_every_integrator() {
    for integrator in INTEGRATORS {
        let mut s = session(&wall("", false), integrator);
        s.set_aovs(&["normal", "albedo"]).unwrap();
        let names = s.integrator().layer_names();
        assert_eq!(&names[names.len() - 2..], ["albedo", "normal"], "{integrator}");
        let out = render(&s, 4);
        for p in layer(&out, "albedo").pixels {
            assert!(
                (p.r - 0.3).abs() < 1e-4 && (p.g - 0.5).abs() < 1e-4 && (p.b - 0.7).abs() < 1e-4,
                "{integrator}: {p:?}"
            );
        }
        for p in layer(&out, "normal").pixels {
            assert!(p.r.abs() < 1e-4 && p.g.abs() < 1e-4 && (p.b - 1.0).abs() < 1e-4, "{integrator}: {p:?}");
        }
    }
}

#[test]
fn guides_do_not_change_the_image() {
    for integrator in INTEGRATORS {
        let plain = render(&session(&wall("", false), integrator), 3).image();
        let mut s = session(&wall("", false), integrator);
        s.set_aovs(&["albedo", "normal"]).unwrap();
        let guided = render(&s, 3).image();
        let bits =
            |i: &Image| i.pixels.iter().flat_map(|p| [p.r.to_bits(), p.g.to_bits(), p.b.to_bits()]).collect::<Vec<_>>();
        assert_eq!(bits(&plain), bits(&guided), "{integrator}");
    }
}

#[test]
fn a_mirror_shows_the_albedo_of_what_it_reflects() {
    // a mirror of reflectance 0.5 at 45 degrees turns the camera's view onto the wall
    let xml = wall("", false).replace(
        "<shape type=\"rectangle\">",
        r#"<shape type="rectangle"><transform name="to_world"><rotate y="1" angle="-45"/><translate z="2"/></transform>
            <bsdf type="conductor"><string name="material" value="none"/><rgb name="specular_reflectance" value="0.5"/></bsdf></shape>
        <shape type="rectangle" id="unused">"#,
    );
    let xml = xml.replace(
        r#"<shape type="rectangle" id="unused"><transform name="to_world"><scale value="10"/></transform>"#,
        r#"<shape type="rectangle"><transform name="to_world"><scale value="10"/><rotate y="1" angle="90"/><translate x="-3"/></transform>"#,
    );
    let mut s = session(&xml, "path");
    s.set_aovs(&["albedo", "normal"]).unwrap();
    let out = render(&s, 4);
    let centre = layer(&out, "albedo").pixels[6 * 12 + 6];
    assert!((centre.r - 0.15).abs() < 1e-3 && (centre.b - 0.35).abs() < 1e-3, "{centre:?}");
    let n = layer(&out, "normal").pixels[6 * 12 + 6];
    assert!((n.r - 1.0).abs() < 1e-3, "the wall at x = -3 faces +x: {n:?}");
}

#[test]
fn in_thick_fog_the_guides_are_the_mediums() {
    let fog = r#"<medium type="homogeneous" id="fog"><rgb name="sigma_t" value="20"/><rgb name="albedo" value="0.8, 0.6, 0.4"/></medium>"#;
    for integrator in ["volpath", "sppm"] {
        let mut s = session(&wall(fog, true), integrator);
        s.set_aovs(&["albedo", "normal"]).unwrap();
        let out = render(&s, 4);
        let a = mean(&layer(&out, "albedo"));
        assert!(
            (a.r - 0.8).abs() < 0.01 && (a.g - 0.6).abs() < 0.01 && (a.b - 0.4).abs() < 0.01,
            "{integrator}: {a:?}"
        );
        // the reversed camera ray: towards +z, spread by the field of view
        let n = mean(&layer(&out, "normal"));
        assert!(n.b > 0.95 && n.r.abs() < 0.05 && n.g.abs() < 0.05, "{integrator}: {n:?}");
    }
}

#[test]
fn guides_are_refused_where_they_have_no_meaning() {
    let mut s = load(&wall(r#"<integrator type="moment"><integrator type="path"/></integrator>"#, false)).unwrap();
    assert!(s.set_aovs(&["albedo"]).unwrap_err().contains("moment"));
    let mut p = session(&wall("", false), "path");
    assert!(p.set_aovs(&["caustic"]).unwrap_err().contains("photon mapper"));
    assert!(p.set_aovs(&["albedo", "shininess"]).unwrap_err().contains("albedo, normal"));
}
