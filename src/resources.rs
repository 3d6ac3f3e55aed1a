//! Memory estimates, checked before large allocations so that an oversized scene or image is
//! refused with a message instead of exhausting the machine.

/// Bytes of memory the machine has available now (Linux's `MemAvailable`), if known.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Bytes the BVH needs for `primitives` primitives, including its build's temporaries (the
/// PLOC build keeps boxes, a binary BVH and the final 8-wide nodes at once).
pub fn bvh_memory_estimate(primitives: u64) -> u64 {
    primitives * 224
}

/// `bytes` as GiB with two decimals.
pub fn gib(bytes: u64) -> String {
    format!("{:.2} GiB", bytes as f64 / (1u64 << 30) as f64)
}
