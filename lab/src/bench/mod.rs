//! Benchmarks behind the README's speed claims, natively and in Node in one run: capture speed
//! ([`capture`]), the image token's rendering and features ([`image`]), burn's CPU backends ([`backends`]), the window's matrix products and peak
//! arithmetic ([`roofline`]); [`node`] builds the npm package and times it in Node. Descriptions
//! ([`describe`]) run on the server only, so natively only.

pub mod backends;
pub mod capture;
pub mod describe;
pub mod image;
pub mod node;
pub mod roofline;

/// The CPU and its thread count, as the reports name the machine.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| info.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{cpu}, {} CPU threads available", std::thread::available_parallelism().map_or(0, |n| n.get()))
}

/// Peak resident memory of this process (Linux `VmHWM`), bytes.
pub fn peak_memory_bytes() -> Option<u64> {
    process_memory_bytes("self", "VmHWM:")
}

/// A memory line (`VmHWM:`, `VmRSS:`) of `/proc/<process>/status` (a pid, or `self`), bytes.
pub fn process_memory_bytes(process: &str, field: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{process}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}
