//! A packed single-precision matrix product (the BLIS scheme: B packed into 32-column panels,
//! A into 12-row panels, a 12 x 32 register tile) with an AVX-512 micro-kernel chosen at run
//! time and a portable one elsewhere.
//!
//! Why not a library: training must give the same bits on every machine. Both micro-kernels
//! compute every output element the same way, `c = fma(a_k, b_k, c)` for k = 0, 1, ... in
//! order, starting from `beta * c`, and blocking only changes which elements are computed
//! together, never the order of one element's sum. So the AVX-512, AVX2 and portable paths
//! (and any thread split above them) agree bit for bit.

use std::cell::RefCell;

/// Rows of the register tile.
pub const MR: usize = 12;
/// Columns of the register tile (two 16-lane vectors).
pub const NR: usize = 32;
/// Depth of one packed block: a B micro-panel (KC x NR floats, 32 KiB) stays in L1.
const KC: usize = 256;
/// Rows of one packed A block (MC x KC floats, 144 KiB) kept in L2.
const MC: usize = 144;
/// Columns of one packed B block.
const NC: usize = 1024;

/// A read-only strided matrix: element (i, j) at `data[i * rs + j * cs]`.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub data: &'a [f32],
    pub rs: usize,
    pub cs: usize,
}

thread_local! {
    /// Packing buffers, grown once per thread and reused (no allocation per product).
    static PACK: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kernel {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Portable,
}

fn kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f") {
            return Kernel::Avx512;
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            return Kernel::Avx2;
        }
    }
    Kernel::Portable
}

/// Name of the micro-kernel this machine runs (for benchmark tables).
pub fn kernel_name() -> &'static str {
    match kernel() {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => "avx512",
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => "avx2+fma",
        Kernel::Portable => "portable",
    }
}

/// `C (m x n, row-major, row stride ldc) = A (m x k) * B (k x n) + beta * C`.
///
/// # Panics
/// When a view or `c` is too short for the shape.
#[allow(clippy::too_many_arguments)]
pub fn sgemm(m: usize, k: usize, n: usize, a: View, b: View, beta: f32, c: &mut [f32], ldc: usize) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(
        ldc >= n && c.len() >= (m - 1) * ldc + n,
        "sgemm: C too short"
    );
    if k > 0 {
        let last = |v: &View, rows: usize, cols: usize| (rows - 1) * v.rs + (cols - 1) * v.cs;
        assert!(last(&a, m, k) < a.data.len(), "sgemm: A too short");
        assert!(last(&b, k, n) < b.data.len(), "sgemm: B too short");
    }
    for i in 0..m {
        let row = &mut c[i * ldc..i * ldc + n];
        if beta == 0.0 {
            row.fill(0.0);
        } else if beta != 1.0 {
            row.iter_mut().for_each(|v| *v *= beta);
        }
    }
    if k == 0 {
        return;
    }
    let kern = kernel();
    PACK.with(|buf| {
        let (pa, pb) = &mut *buf.borrow_mut();
        pa.resize(MC * KC, 0.0);
        pb.resize(NC.div_ceil(NR) * NR * KC, 0.0);
        for jc in (0..n).step_by(NC) {
            let nc = NC.min(n - jc);
            for pc in (0..k).step_by(KC) {
                let kc = KC.min(k - pc);
                pack_b(kc, nc, &b, pc, jc, pb);
                for ic in (0..m).step_by(MC) {
                    let mc = MC.min(m - ic);
                    pack_a(mc, kc, &a, ic, pc, pa);
                    for jr in (0..nc).step_by(NR) {
                        let nr = NR.min(nc - jr);
                        let bp = &pb[jr * kc..(jr + NR) * kc];
                        for ir in (0..mc).step_by(MR) {
                            let mr = MR.min(mc - ir);
                            let ap = &pa[ir * kc..(ir + MR) * kc];
                            let off = (ic + ir) * ldc + jc + jr;
                            tile(kern, kc, ap, bp, &mut c[off..], ldc, mr, nr);
                        }
                    }
                }
            }
        }
    });
}

/// A panels: for each MR rows, kc steps of MR values (rows past `mc` zero).
fn pack_a(mc: usize, kc: usize, a: &View, i0: usize, p0: usize, out: &mut [f32]) {
    for ir in (0..mc).step_by(MR) {
        let panel = &mut out[ir * kc..(ir + MR) * kc];
        let rows = MR.min(mc - ir);
        if a.cs == 1 {
            // Row-major A: read each row contiguously, write it strided into the panel.
            if rows < MR {
                panel.fill(0.0);
            }
            for ii in 0..rows {
                let base = (i0 + ir + ii) * a.rs + p0;
                for (p, &v) in a.data[base..base + kc].iter().enumerate() {
                    panel[p * MR + ii] = v;
                }
            }
            continue;
        }
        for p in 0..kc {
            let dst = &mut panel[p * MR..(p + 1) * MR];
            let base = (p0 + p) * a.cs + (i0 + ir) * a.rs;
            for (ii, d) in dst.iter_mut().enumerate() {
                *d = if ii < rows {
                    a.data[base + ii * a.rs]
                } else {
                    0.0
                };
            }
        }
    }
}

/// B panels: for each NR columns, kc steps of NR values (columns past `nc` zero).
fn pack_b(kc: usize, nc: usize, b: &View, p0: usize, j0: usize, out: &mut [f32]) {
    for jr in (0..nc).step_by(NR) {
        let panel = &mut out[jr * kc..(jr + NR) * kc];
        let cols = NR.min(nc - jr);
        for p in 0..kc {
            let dst = &mut panel[p * NR..(p + 1) * NR];
            let base = (p0 + p) * b.rs + j0 * b.cs + jr * b.cs;
            if b.cs == 1 && cols == NR {
                dst.copy_from_slice(&b.data[base..base + NR]);
                continue;
            }
            for (jj, d) in dst.iter_mut().enumerate() {
                *d = if jj < cols {
                    b.data[base + jj * b.cs]
                } else {
                    0.0
                };
            }
        }
    }
}

/// One register tile: `C[0..mr, 0..nr] += A panel * B panel`; partial tiles go through a
/// full-size copy so the micro-kernels only ever see whole tiles.
#[allow(clippy::too_many_arguments)]
fn tile(
    kern: Kernel,
    kc: usize,
    ap: &[f32],
    bp: &[f32],
    c: &mut [f32],
    ldc: usize,
    mr: usize,
    nr: usize,
) {
    let mut local = [0.0f32; MR * NR];
    let full = mr == MR && nr == NR;
    if !full {
        for i in 0..mr {
            local[i * NR..i * NR + nr].copy_from_slice(&c[i * ldc..i * ldc + nr]);
        }
    } else {
        assert!(c.len() >= (MR - 1) * ldc + NR);
    }
    let (cp, ld) = if full {
        (c.as_mut_ptr(), ldc)
    } else {
        (local.as_mut_ptr(), NR)
    };
    assert!(ap.len() >= kc * MR && bp.len() >= kc * NR);
    // SAFETY: `cp` addresses MR rows of NR floats at stride `ld` (checked above for `c`, by
    // construction for `local`); the panels hold kc * MR and kc * NR floats (asserted). The
    // AVX variants run only where the CPU reported those features.
    unsafe {
        match kern {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => micro_avx512(kc, ap.as_ptr(), bp.as_ptr(), cp, ld),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => micro_avx2(kc, ap.as_ptr(), bp.as_ptr(), cp, ld),
            Kernel::Portable => micro_portable(kc, ap.as_ptr(), bp.as_ptr(), cp, ld),
        }
    }
    if !full {
        for i in 0..mr {
            c[i * ldc..i * ldc + nr].copy_from_slice(&local[i * NR..i * NR + nr]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn micro_avx512(kc: usize, ap: *const f32, bp: *const f32, c: *mut f32, ldc: usize) {
    use std::arch::x86_64::*;
    let mut acc = [[_mm512_setzero_ps(); 2]; MR];
    for (i, row) in acc.iter_mut().enumerate() {
        row[0] = _mm512_loadu_ps(c.add(i * ldc));
        row[1] = _mm512_loadu_ps(c.add(i * ldc + 16));
    }
    for p in 0..kc {
        let b0 = _mm512_loadu_ps(bp.add(p * NR));
        let b1 = _mm512_loadu_ps(bp.add(p * NR + 16));
        let a = ap.add(p * MR);
        for (i, row) in acc.iter_mut().enumerate() {
            let ai = _mm512_set1_ps(*a.add(i));
            row[0] = _mm512_fmadd_ps(ai, b0, row[0]);
            row[1] = _mm512_fmadd_ps(ai, b1, row[1]);
        }
    }
    for (i, row) in acc.iter().enumerate() {
        _mm512_storeu_ps(c.add(i * ldc), row[0]);
        _mm512_storeu_ps(c.add(i * ldc + 16), row[1]);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn micro_avx2(kc: usize, ap: *const f32, bp: *const f32, c: *mut f32, ldc: usize) {
    micro_portable(kc, ap, bp, c, ldc)
}

/// The reference micro-kernel: eight columns at a time, the same per-element FMA sequence as
/// the AVX-512 one (`mul_add` is a fused multiply-add everywhere).
#[inline(always)]
unsafe fn micro_portable(kc: usize, ap: *const f32, bp: *const f32, c: *mut f32, ldc: usize) {
    const W: usize = 8;
    for j0 in (0..NR).step_by(W) {
        let mut acc = [[0.0f32; W]; MR];
        for (i, row) in acc.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = *c.add(i * ldc + j0 + j);
            }
        }
        for p in 0..kc {
            let b = bp.add(p * NR + j0);
            let a = ap.add(p * MR);
            for (i, row) in acc.iter_mut().enumerate() {
                let ai = *a.add(i);
                for (j, v) in row.iter_mut().enumerate() {
                    *v = ai.mul_add(*b.add(j), *v);
                }
            }
        }
        for (i, row) in acc.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                *c.add(i * ldc + j0 + j) = *v;
            }
        }
    }
}

/// Measured peak single-precision FMA throughput of one core (FLOP/s): independent chains of
/// register FMAs for about `seconds`, at the widest vector this machine runs.
pub fn peak_flops_one_core(seconds: f64) -> f64 {
    let start = std::time::Instant::now();
    let mut flops = 0.0f64;
    let mut acc = [[1.0f32; 16]; 16];
    while start.elapsed().as_secs_f64() < seconds {
        flops += fma_burst(&mut acc);
    }
    std::hint::black_box(&acc);
    flops / start.elapsed().as_secs_f64()
}

fn fma_burst(acc: &mut [[f32; 16]; 16]) -> f64 {
    const ROUNDS: usize = 100_000;
    #[cfg(target_arch = "x86_64")]
    if kernel() == Kernel::Avx512 {
        // SAFETY: runs only where AVX-512F was detected.
        unsafe { burst_avx512(acc, ROUNDS) };
        return (ROUNDS * 16 * 16 * 2) as f64;
    }
    let (m, a) = (
        std::hint::black_box(0.999_f32),
        std::hint::black_box(1e-3_f32),
    );
    for _ in 0..ROUNDS / 16 {
        for row in acc.iter_mut() {
            for v in row.iter_mut() {
                *v = v.mul_add(m, a);
            }
        }
    }
    (ROUNDS / 16 * 16 * 16 * 2) as f64
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn burst_avx512(acc: &mut [[f32; 16]; 16], rounds: usize) {
    use std::arch::x86_64::*;
    let mut r = [_mm512_setzero_ps(); 16];
    for (v, a) in r.iter_mut().zip(acc.iter()) {
        *v = _mm512_loadu_ps(a.as_ptr());
    }
    let m = _mm512_set1_ps(std::hint::black_box(0.999));
    let a = _mm512_set1_ps(std::hint::black_box(1e-3));
    for _ in 0..rounds {
        for v in r.iter_mut() {
            *v = _mm512_fmadd_ps(*v, m, a);
        }
    }
    for (v, a) in r.iter().zip(acc.iter_mut()) {
        _mm512_storeu_ps(a.as_mut_ptr(), *v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, k: usize, n: usize, a: &View, b: &View, c: &mut [f32], ldc: usize) {
        for i in 0..m {
            for j in 0..n {
                let mut s = c[i * ldc + j];
                for p in 0..k {
                    s = a.data[i * a.rs + p * a.cs].mul_add(b.data[p * b.rs + j * b.cs], s);
                }
                c[i * ldc + j] = s;
            }
        }
    }

    /// Every shape class (partial tiles, several K, M and N blocks) and both strides of A and
    /// B equal a naive sequential-FMA loop bit for bit, on whichever micro-kernel this
    /// machine runs: the property cross-machine determinism rests on.
    #[test]
    fn packed_product_equals_sequential_fma_bit_for_bit() {
        let mut rng = crate::rng::Rng::new(4);
        for &(m, k, n) in &[
            (1, 1, 1),
            (13, 7, 33),
            (12, 256, 32),
            (150, 300, 70),
            (7, 600, 1100),
        ] {
            let a: Vec<f32> = (0..m * k).map(|_| rng.normal() as f32).collect();
            let b: Vec<f32> = (0..k * n).map(|_| rng.normal() as f32).collect();
            let c0: Vec<f32> = (0..m * (n + 3)).map(|_| rng.normal() as f32).collect();
            for a_t in [false, true] {
                for b_t in [false, true] {
                    let av = if a_t {
                        View {
                            data: &a,
                            rs: 1,
                            cs: m,
                        }
                    } else {
                        View {
                            data: &a,
                            rs: k,
                            cs: 1,
                        }
                    };
                    let bv = if b_t {
                        View {
                            data: &b,
                            rs: 1,
                            cs: k,
                        }
                    } else {
                        View {
                            data: &b,
                            rs: n,
                            cs: 1,
                        }
                    };
                    let mut want = c0.clone();
                    naive(m, k, n, &av, &bv, &mut want, n + 3);
                    let mut got = c0.clone();
                    sgemm(m, k, n, av, bv, 1.0, &mut got, n + 3);
                    assert!(
                        want.iter()
                            .zip(&got)
                            .all(|(x, y)| x.to_bits() == y.to_bits()),
                        "{m}x{k}x{n} a_t {a_t} b_t {b_t}"
                    );
                }
            }
        }
    }
}
