//! Helpers shared by the integration tests: load scenes from XML text and render them small.
#![allow(dead_code)]

use std::path::Path;

use caustica::image_io::Image;
use caustica::render::{RenderOptions, Silent, render};
use caustica::scene::build::{LoadOptions, LoadedScene, load_str};
use caustica::scene::{Scene, SceneError};

/// Loads scene XML given as text (relative paths resolve against the tests folder).
pub fn load(xml: &str) -> Result<LoadedScene, SceneError> {
    load_with(xml, &LoadOptions::default())
}

/// Loads scene XML with options.
pub fn load_with(xml: &str, opts: &LoadOptions) -> Result<LoadedScene, SceneError> {
    load_str(xml, &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("inline.xml"), opts)
}

/// Renders a scene with its own integrator and returns the image and its layers.
pub fn render_scene(scene: &Scene, spp: u32, seed: u64, threads: Option<usize>) -> Vec<Image> {
    let opts = RenderOptions { spp, seed, threads, time_limit: None, tile_size: 16 };
    let out = render(scene, &scene.integrator, &opts, &Silent);
    assert_eq!(out.spp, spp);
    let (w, h) = scene.resolution();
    (0..out.film.layers()).map(|l| Image { width: w, height: h, pixels: out.film.develop(l) }).collect()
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
