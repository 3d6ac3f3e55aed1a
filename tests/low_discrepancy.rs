//! The photon mapper's `low_discrepancy` sampling: its camera samples come from the
//! Owen-scrambled Sobol sequence whatever the scene's sampler, which measures a pixel's
//! footprint (here: how much of it an emitter's edge covers) far more exactly than independent
//! numbers at the same sample count, and just as unbiasedly.

mod common;

use common::*;

const W: u32 = 16;
const FOV: f32 = 40.0;
const DEPTH: f32 = 5.0;
/// The emitting rectangle's extent, facing the camera at distance `DEPTH`.
const X: (f32, f32) = (-0.77, 0.53);
const Y: (f32, f32) = (-0.61, 0.89);

fn scene(low_discrepancy: bool) -> String {
    let (cx, cy, sx, sy) = ((X.0 + X.1) / 2.0, (Y.0 + Y.1) / 2.0, (X.1 - X.0) / 2.0, (Y.1 - Y.0) / 2.0);
    format!(
        r#"<scene version="3.0.0">
            <integrator type="photonmapper"><boolean name="low_discrepancy" value="{low_discrepancy}"/>
                <integer name="photons_per_pass" value="1000"/></integrator>
            <sensor type="perspective"><float name="fov" value="{FOV}"/>
                <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
                <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
                <film type="hdrfilm"><integer name="width" value="{W}"/><integer name="height" value="{W}"/><rfilter type="box"/></film>
            </sensor>
            <shape type="rectangle">
                <transform name="to_world"><scale x="{sx}" y="{sy}"/><rotate y="1" angle="180"/><translate x="{cx}" y="{cy}" z="{DEPTH}"/></transform>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter>
            </shape>
        </scene>"#
    )
}

/// The exact share of each pixel the rectangle covers: its image is an axis-aligned rectangle
/// on the film (image x grows towards camera −x, y downwards).
fn coverage() -> Vec<f64> {
    let t = (FOV as f64 / 2.0).to_radians().tan() * DEPTH as f64;
    let film = |v: f64| (1.0 - v / t) * 0.5 * W as f64;
    let (fx0, fx1) = (film(X.1 as f64), film(X.0 as f64));
    let (fy0, fy1) = (film(Y.1 as f64), film(Y.0 as f64));
    let overlap = |a: f64, b: f64, lo: f64, hi: f64| (b.min(hi) - a.max(lo)).max(0.0);
    let mut out = Vec::new();
    for y in 0..W {
        for x in 0..W {
            let (x, y) = (x as f64, y as f64);
            out.push(overlap(fx0, fx1, x, x + 1.0) * overlap(fy0, fy1, y, y + 1.0));
        }
    }
    out
}

/// Mean squared error of the pixels against the exact coverage, and the image's mean minus
/// the exact mean, over `seeds` renders.
fn errors(low_discrepancy: bool, seeds: u64) -> (f64, f64) {
    let exact = coverage();
    let session = load(&scene(low_discrepancy)).unwrap();
    let (mut mse, mut bias) = (0.0, 0.0);
    for seed in 0..seeds {
        let img = render_scene(&session, 64, seed, None).swap_remove(0);
        for (p, e) in img.pixels.iter().zip(&exact) {
            let v = p.mean() as f64;
            mse += (v - e) * (v - e);
            bias += v - e;
        }
    }
    let n = (seeds as usize * exact.len()) as f64;
    (mse / n, bias / n)
}

#[test]
fn stratified_camera_samples_measure_an_edge_more_exactly() {
    assert!(coverage().iter().any(|&c| c > 0.05 && c < 0.95), "the edges must cut pixels");
    let (mse_ld, bias_ld) = errors(true, 8);
    let (mse_ind, bias_ind) = errors(false, 8);
    eprintln!(
        "low discrepancy: mse {mse_ld:.3e}, bias {bias_ld:.2e}; independent: mse {mse_ind:.3e}, bias {bias_ind:.2e}"
    );
    assert!(mse_ld * 4.0 < mse_ind, "Sobol {mse_ld} vs independent {mse_ind}");
    // both unbiased: the mean over 8 × 256 pixels is within a few standard errors of exact
    let se = (mse_ind / (8.0 * (W * W) as f64)).sqrt();
    assert!(bias_ind.abs() < 5.0 * se && bias_ld.abs() < 5.0 * se, "bias {bias_ld} / {bias_ind} (se {se})");
}
