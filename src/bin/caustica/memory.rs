//! Memory estimates checked before a render starts.

use caustica::resources::{available_memory, gib};
use caustica::session::Session;

/// Refuses a render whose film (plus tiles in flight) and integrator data would exceed
/// `--max-memory` or the available memory, stating the estimate.
pub fn check(session: &Session, max_memory: Option<u64>) -> Result<(), String> {
    let estimate = session.memory_estimate();
    let photons = session.integrator().memory_estimate();
    let limit = max_memory.or_else(available_memory);
    if let Some(limit) = limit {
        if estimate > limit {
            let what = if max_memory.is_some() { "--max-memory" } else { "the memory available" };
            let vertices = session.light_path_memory();
            let parts = if photons > 0 {
                format!(" ({} of it for photon maps)", gib(photons))
            } else if vertices > 0 {
                format!(
                    " ({} of it for an iteration's light vertices and a pass's lens splats, one light path a pixel)",
                    gib(vertices)
                )
            } else {
                String::new()
            };
            return Err(format!(
                "this render needs about {}{parts}, more than {what} ({}); render a smaller image (--res) or use fewer photons",
                gib(estimate),
                gib(limit)
            ));
        }
    }
    Ok(())
}
