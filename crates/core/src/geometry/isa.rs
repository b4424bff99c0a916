//! The vector instruction set that ray queries run on, chosen once per structure when it is built.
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

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Set {
    /// What the target is compiled for (SSE2 on x86-64).
    #[default]
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
}

impl Isa {
    pub const BASELINE: Isa = Isa(Set::Baseline);

    /// The best this machine runs.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa(Set::Avx2);
        }
        Isa::BASELINE
    }

    /// Whether AVX2 code may run (the machine has it).
    #[inline(always)]
    pub fn avx2(self) -> bool {
        self.0 == Set::Avx2
    }
}
