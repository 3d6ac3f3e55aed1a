//! Helpers shared by the integration tests: load scenes from XML text and render them small.
#![allow(dead_code)]

use std::path::Path;

use caustica::image_io::Image;
use caustica::render::{Budget, Silent};
use caustica::scene::SceneError;
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

/// Loads scene XML given as text (relative paths resolve against the tests folder).
pub fn load(xml: &str) -> Result<Session, SceneError> {
    load_with(xml, &LoadOptions::default())
}

/// Loads scene XML with options.
pub fn load_with(xml: &str, opts: &LoadOptions) -> Result<Session, SceneError> {
    Session::load_str(xml, &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("inline.xml"), opts)
}

/// Renders a scene with its own integrator at `spp` and returns the image and its layers.
pub fn render_scene(session: &Session, spp: u32, seed: u64, threads: Option<usize>) -> Vec<Image> {
    let settings = RenderSettings { budget: Budget::samples(spp), seed: Some(seed), threads };
    let out = session.render(&settings, &Silent);
    assert_eq!(out.samples, spp);
    (0..out.film.layers()).map(|l| out.layer(l)).collect()
}

/// A sensor block at `origin` looking at `target`, `res`² pixels, a box filter.
pub fn sensor(origin: &str, target: &str, fov: f32, res: u32, spp: u32) -> String {
    format!(
        r#"<sensor type="perspective">
            <float name="fov" value="{fov}"/>
            <transform name="to_world"><lookat origin="{origin}" target="{target}" up="0, 1, 0"/></transform>
            <sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>
            <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/><rfilter type="box"/></film>
        </sensor>"#
    )
}

/// Mean of all channels of an image.
pub fn mean(img: &Image) -> f64 {
    img.pixels.iter().map(|p| p.mean() as f64).sum::<f64>() / img.pixels.len() as f64
}
