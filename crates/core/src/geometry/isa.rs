//! The vector instruction set that ray queries run on, chosen once per structure when it is built.
//!
//! Every choice runs the same IEEE operations in the same order (Rust never contracts a multiply
//! and an add into an FMA), so the results are bit for bit the same on every machine; a wider
//! choice only encodes them better (AVX's three-operand forms need no register copies) or runs
//! more lanes per instruction.

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Isa {
    /// What the target is compiled for (SSE2 on x86-64).
    #[default]
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
}

impl Isa {
    /// The best this machine runs.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Baseline
    }
}
