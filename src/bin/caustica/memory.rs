//! Memory estimates checked before a render starts.

use caustica::film::Film;
use caustica::scene::Scene;

/// Bytes of memory the machine has available (Linux: MemAvailable), if known.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn gib(b: u64) -> String {
    format!("{:.2} GiB", b as f64 / (1u64 << 30) as f64)
}

/// Refuses a render whose film (plus per-thread tiles) would exceed `--max-memory` or the
/// available memory, stating the estimate.
pub fn check(scene: &Scene, layers: usize, max_memory: Option<u64>) -> Result<(), String> {
    let (w, h) = scene.resolution();
    let film = Film::memory_estimate(w, h, layers);
    // tiles of one pass are all alive before they are merged: about the film's size in f32
    let tiles = film / 2;
    let estimate = film + tiles;
    let limit = max_memory.or_else(available_memory);
    if let Some(limit) = limit {
        if estimate > limit {
            let what = if max_memory.is_some() { "--max-memory" } else { "the memory available" };
            return Err(format!(
                "a {w}×{h} image needs about {} for its film, more than {what} ({}); render a smaller image (--res)",
                gib(estimate),
                gib(limit)
            ));
        }
    }
    Ok(())
}
