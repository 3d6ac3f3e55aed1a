//! Memory estimates checked before a render starts.

use caustica::resources::{available_memory, gib};
use caustica::session::Session;

/// Refuses a render whose film (plus tiles in flight) and integrator data would exceed
/// `--max-memory` or the available memory, stating the estimate.
pub fn check(session: &Session, max_memory: Option<u64>) -> Result<(), String> {
    let estimate = session.memory_estimate();
    let limit = max_memory.or_else(available_memory);
    if let Some(limit) = limit {
        if estimate.total() > limit {
            let what = if max_memory.is_some() { "--max-memory" } else { "the memory available" };
            let parts = if estimate.photon_maps > 0 {
                format!(" ({} of it for photon maps)", gib(estimate.photon_maps))
            } else if estimate.light_paths > 0 {
                let per_pixel = match session.integrator() {
                    caustica::integrator::Integrator::Vcm(c) => c.light_paths_per_pixel,
                    _ => 1,
                };
                let paths =
                    if per_pixel == 1 { "one light path".to_string() } else { format!("{per_pixel} light paths") };
                format!(
                    " ({} of it for an iteration's light vertices and a pass's lens splats, {paths} a pixel)",
                    gib(estimate.light_paths)
                )
            } else {
                String::new()
            };
            return Err(format!(
                "this render needs about {}{parts}, more than {what} ({}); render a smaller image (--res) or use fewer photons",
                gib(estimate.total()),
                gib(limit)
            ));
        }
    }
    Ok(())
}
