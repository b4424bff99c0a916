//! The vector instruction set that ray queries and the path tracer's lane loops run on, chosen
//! once per structure (a BVH, a set of lanes) when it is made.
//!
//! Every choice runs the same IEEE operations in the same order (Rust never contracts a multiply
//! and an add into an FMA, and the AVX2 node test uses the instructions that the portable one
//! compiles to), so the results are bit for bit the same on every machine; a wider choice only
//! encodes them better (AVX's three-operand forms need no register copies) or runs more lanes
//! per instruction.

/// An instruction set this machine has: only `detect` can name one beyond the baseline, which
/// is what makes the `unsafe` calls behind `avx2` sound.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Isa(Set);

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
enum Set {
    /// What the target is compiled for (SSE2 on x86-64).
    #[default]
    Baseline,
    /// x86-64 with AVX2 and FMA.
    Avx2,
    /// x86-64 with AVX-512 F/DQ/VL/BW besides (64-bit multiplies in vectors for the random numbers).
    Avx512,
}

impl Isa {
    pub const BASELINE: Isa = Isa(Set::Baseline);

    /// The best this machine runs.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                if has!("avx512f") && has!("avx512dq") && has!("avx512vl") && has!("avx512bw") {
                    return Isa(Set::Avx512);
                }
                return Isa(Set::Avx2);
            }
        }
        Isa::BASELINE
    }

    /// Every set this machine runs, from the baseline up to `detect()` (to test each against
    /// the others).
    pub fn available() -> Vec<Isa> {
        let best = Isa::detect();
        [Set::Baseline, Set::Avx2, Set::Avx512].into_iter().map(Isa).filter(|i| i.0 <= best.0).collect()
    }

    /// Whether AVX2 and FMA code may run (the machine has them).
    #[inline(always)]
    pub fn avx2(self) -> bool {
        matches!(self.0, Set::Avx2 | Set::Avx512)
    }

    /// Whether AVX-512 (F, DQ, VL, BW) code may run.
    #[inline(always)]
    pub fn avx512(self) -> bool {
        self.0 == Set::Avx512
    }
}
