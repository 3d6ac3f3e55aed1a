//! Memory estimates checked before a render starts.

use caustica::film::Film;
use caustica::integrator::IntegratorConfig;
use caustica::resources::{available_memory, gib};
use caustica::scene::Scene;

/// Refuses a render whose film (plus per-thread tiles) would exceed `--max-memory` or the
/// available memory, stating the estimate.
pub fn check(scene: &Scene, config: &IntegratorConfig, max_memory: Option<u64>) -> Result<(), String> {
    let (w, h) = scene.resolution();
    let film = Film::memory_estimate(w, h, config.layer_names().len());
    // tiles of one pass are all alive before they are merged: about the film's size in f32
    let tiles = film / 2;
    let photons = config.memory_estimate();
    let estimate = film + tiles + photons;
    let limit = max_memory.or_else(available_memory);
    if let Some(limit) = limit {
        if estimate > limit {
            let what = if max_memory.is_some() { "--max-memory" } else { "the memory available" };
            let parts = if photons > 0 { format!(" ({} of it for photon maps)", gib(photons)) } else { String::new() };
            return Err(format!(
                "this render needs about {}{parts}, more than {what} ({}); render a smaller image (--res) or use fewer photons",
                gib(estimate),
                gib(limit)
            ));
        }
    }
    Ok(())
}
