//! What bounds a window's capture in wasm: the matrix multiplications burn-flex runs (through the
//! `gemm` crate) timed on given shapes, and the peak arithmetic rate of the vector instructions
//! each target has. The same code is compiled natively (called by `bench roofline`) and to
//! wasm32 (exported without wasm-bindgen, timed by `scripts/roofline.mjs`).

/// Vector arithmetic whose peak rate a probe measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Probe {
    /// 4-lane multiply, then add: wasm SIMD's only way (SSE natively).
    NarrowMulAdd,
    /// 8-lane fused multiply-add (AVX2 + FMA): what native gemm runs on x86-64.
    WideFma,
    /// 4-lane relaxed fused multiply-add: wasm relaxed SIMD (behind a flag in Node 20).
    RelaxedMadd,
}

impl Probe {
    pub const ALL: [Probe; 3] = [Probe::NarrowMulAdd, Probe::WideFma, Probe::RelaxedMadd];

    pub fn name(self) -> &'static str {
        match self {
            Probe::NarrowMulAdd => "narrow_mul_add",
            Probe::WideFma => "wide_fma",
            Probe::RelaxedMadd => "relaxed_madd",
        }
    }

    /// Floating-point operations of one probe iteration (a multiply and an add per lane and chain).
    pub fn flops_per_iteration(self) -> f64 {
        let lanes = if self == Probe::WideFma { 8 } else { 4 };
        (2 * lanes * CHAINS) as f64
    }
}

/// Independent accumulator chains: enough to hide latency on 2 to 3 ports, few enough to stay in
/// 16 vector registers.
const CHAINS: usize = 12;
const SCALE: f32 = 0.999_999;
const OFFSET: f32 = 1e-6;

/// The chains' first value, hidden from the optimiser: 1.0 is a fixed point of the recurrence
/// in f32, which the compiler would otherwise fold away with the loop.
fn start() -> f32 {
    core::hint::black_box(1.0)
}

/// `iterations` of `acc = acc * SCALE + OFFSET` on every chain; `None` where this target or CPU
/// lacks the instructions. Returns a sum of the chains, so the work cannot be dropped.
pub fn peak(probe: Probe, iterations: u32) -> Option<f32> {
    #[cfg(target_arch = "x86_64")]
    {
        match probe {
            Probe::NarrowMulAdd => Some(unsafe { x86::narrow(iterations) }),
            Probe::WideFma if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") => {
                Some(unsafe { x86::wide_fma(iterations) })
            }
            _ => None,
        }
    }
    #[cfg(target_arch = "wasm32")]
    {
        match probe {
            Probe::NarrowMulAdd => Some(wasm::narrow(iterations)),
            Probe::RelaxedMadd => Some(unsafe { wasm::relaxed(iterations) }),
            Probe::WideFma => None,
        }
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "wasm32")))]
    {
        let _ = (probe, iterations);
        None
    }
}

/// `iterations` steps of every one of the chains, each starting at [`start`] in all lanes:
/// the one loop every probe runs, with its instruction set's step. Inlined into each probe, so the
/// step compiles with the probe's target features.
#[inline(always)]
fn run_chains<V: Copy>(iterations: u32, first: V, step: impl Fn(V) -> V) -> [V; CHAINS] {
    let mut acc = [first; CHAINS];
    for _ in 0..iterations {
        for a in acc.iter_mut() {
            *a = step(*a);
        }
    }
    acc
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{OFFSET, SCALE, run_chains, start};
    use std::arch::x86_64::*;

    pub unsafe fn narrow(iterations: u32) -> f32 {
        unsafe {
            let (scale, offset) = (_mm_set1_ps(SCALE), _mm_set1_ps(OFFSET));
            let acc = run_chains(iterations, _mm_set1_ps(start()), |a| _mm_add_ps(_mm_mul_ps(a, scale), offset));
            let mut sum = [0f32; 4];
            _mm_storeu_ps(sum.as_mut_ptr(), acc.iter().fold(_mm_setzero_ps(), |s, a| _mm_add_ps(s, *a)));
            sum.iter().sum()
        }
    }

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn wide_fma(iterations: u32) -> f32 {
        let (scale, offset) = (_mm256_set1_ps(SCALE), _mm256_set1_ps(OFFSET));
        let acc = run_chains(iterations, _mm256_set1_ps(start()), |a| _mm256_fmadd_ps(a, scale, offset));
        let mut sum = [0f32; 8];
        unsafe { _mm256_storeu_ps(sum.as_mut_ptr(), acc.iter().fold(_mm256_setzero_ps(), |s, a| _mm256_add_ps(s, *a))) };
        sum.iter().sum()
    }
}

#[cfg(target_arch = "wasm32")]
mod wasm {
    use super::{CHAINS, OFFSET, SCALE, run_chains, start};
    use core::arch::wasm32::*;

    fn total(acc: &[v128; CHAINS]) -> f32 {
        let s = acc.iter().fold(f32x4_splat(0.0), |s, a| f32x4_add(s, *a));
        f32x4_extract_lane::<0>(s) + f32x4_extract_lane::<1>(s) + f32x4_extract_lane::<2>(s) + f32x4_extract_lane::<3>(s)
    }

    pub fn narrow(iterations: u32) -> f32 {
        let (scale, offset) = (f32x4_splat(SCALE), f32x4_splat(OFFSET));
        total(&run_chains(iterations, f32x4_splat(start()), |a| f32x4_add(f32x4_mul(a, scale), offset)))
    }

    #[target_feature(enable = "relaxed-simd")]
    pub unsafe fn relaxed(iterations: u32) -> f32 {
        let (scale, offset) = (f32x4_splat(SCALE), f32x4_splat(OFFSET));
        total(&run_chains(iterations, f32x4_splat(start()), |a| f32x4_relaxed_madd(a, scale, offset)))
    }
}

/// Deterministic operands of an `m x k` by `k x n` product, in [-1, 1).
fn operands(m: usize, k: usize, n: usize) -> (Vec<f32>, Vec<f32>) {
    let value = |i: usize, salt: usize| ((i * 2_654_435_761 + salt) % 2_000) as f32 / 1_000.0 - 1.0;
    ((0..m * k).map(|i| value(i, 17)).collect(), (0..k * n).map(|i| value(i, 91)).collect())
}

/// `c = a b`, row-major, one thread: the call burn-flex's matmul makes.
fn product(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(a.len() == m * k && b.len() == k * n && c.len() == m * n, "operand sizes");
    // Safety: the strides describe the row-major slices checked above.
    unsafe {
        gemm::gemm(
            m, n, k,
            c.as_mut_ptr(), 1, n as isize,
            false,
            a.as_ptr(), 1, k as isize,
            b.as_ptr(), 1, n as isize,
            0.0, 1.0,
            false, false, false,
            gemm::Parallelism::None,
        );
    }
}

/// `reps` products of one shape; returns the sum of the last output.
pub fn gemm_repeated(m: usize, k: usize, n: usize, reps: u32) -> f32 {
    let (a, b) = operands(m, k, n);
    let mut c = vec![0.0; m * n];
    for _ in 0..reps {
        product(m, k, n, &a, &b, &mut c);
    }
    c.iter().sum()
}

/// Largest difference between the gemm product and a plain triple loop, so a timing is of a
/// correct product.
pub fn gemm_error(m: usize, k: usize, n: usize) -> f32 {
    let (a, b) = operands(m, k, n);
    let mut c = vec![0.0; m * n];
    product(m, k, n, &a, &b, &mut c);
    let mut worst = 0f32;
    for i in 0..m {
        for j in 0..n {
            let plain: f32 = (0..k).map(|l| a[i * k + l] * b[l * n + j]).sum();
            worst = worst.max((plain - c[i * n + j]).abs());
        }
    }
    worst
}

/// The wasm module's exports, plain numbers only (no wasm-bindgen); a probe is its place in
/// [`Probe::ALL`], and one this target lacks returns NaN.
#[cfg(target_arch = "wasm32")]
mod exports {
    use super::Probe;

    #[unsafe(no_mangle)]
    pub extern "C" fn roofline_gemm(m: u32, k: u32, n: u32, reps: u32) -> f32 {
        super::gemm_repeated(m as usize, k as usize, n as usize, reps)
    }

    #[unsafe(no_mangle)]
    pub extern "C" fn roofline_gemm_error(m: u32, k: u32, n: u32) -> f32 {
        super::gemm_error(m as usize, k as usize, n as usize)
    }

    #[unsafe(no_mangle)]
    pub extern "C" fn roofline_peak(probe: u32, iterations: u32) -> f32 {
        Probe::ALL.get(probe as usize).and_then(|p| super::peak(*p, iterations)).unwrap_or(f32::NAN)
    }

    #[unsafe(no_mangle)]
    pub extern "C" fn roofline_probe_flops(probe: u32) -> f64 {
        Probe::ALL.get(probe as usize).map_or(f64::NAN, |p| p.flops_per_iteration())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gemm_matches_the_plain_product() {
        for (m, k, n) in [(98, 128, 128), (16, 576, 128), (3, 5, 7)] {
            assert!(gemm_error(m, k, n) < 1e-5 * k as f32, "{m}x{k}x{n}");
        }
    }

    #[test]
    fn the_narrow_probe_computes_its_recurrence() {
        // 1 * s + o, twice, on 12 chains of 4 lanes.
        let once = SCALE + OFFSET;
        let expected = 48.0 * (once * SCALE + OFFSET);
        assert!((peak(Probe::NarrowMulAdd, 2).unwrap() - expected).abs() < 1e-4);
    }
}
