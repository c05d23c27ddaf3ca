// Percentiles and sums of the served MC users' rates (SPEC.md 8). Twin of src/kpi.rs. The
// rates sit where rates_private.wgsl or rates_scratch.wgsl keeps them (`rate_at`,
// `set_rate`).

// The value of rank `k` (0-based, ascending) of the rates at base + lo .. base + hi, hi
// inclusive, left at base + k with nothing greater before it and nothing smaller after it:
// Wirth's selection (Hoare's partition around the value at k). It touches each value about
// three times against a sort's n log n, which matters where every buffer access is a load
// lane by lane; and it needs no recursion. Signed indices: j runs to lo - 1. It ends (the
// host turns naga's loop counters off, `runtime_checks` in src/backend/gpu/device.rs): each
// partition moves i past l or j below r, and the inner scans stop at x's own slot at the
// latest, since neither x < x nor a comparison with NaN holds.
fn select_rank(base: u32, lo: u32, hi: u32, k: u32) -> f32 {
    var l = i32(lo);
    var r = i32(hi);
    let kk = i32(k);
    while l < r {
        let x = rate_at(base + k);
        var i = l;
        var j = r;
        loop {
            while rate_at(base + u32(i)) < x {
                i += 1;
            }
            while x < rate_at(base + u32(j)) {
                j -= 1;
            }
            if i <= j {
                let t = rate_at(base + u32(i));
                set_rate(base + u32(i), rate_at(base + u32(j)));
                set_rate(base + u32(j), t);
                i += 1;
                j -= 1;
            }
            if i > j {
                break;
            }
        }
        if j < kk {
            l = i;
        }
        if kk < i {
            r = j;
        }
    }
    return rate_at(base + k);
}

// The smallest of the rates at base + lo .. base + hi, hi inclusive.
fn min_of(base: u32, lo: u32, hi: u32) -> f32 {
    var m = rate_at(base + lo);
    for (var t = lo + 1u; t <= hi; t++) {
        m = min(m, rate_at(base + t));
    }
    return m;
}

// Rank and fraction of numpy's linear percentile `p` [%] over n sorted values, in integers
// so that f32 cannot move the rank: pos = p (n - 1) / 100.
struct Rank {
    lo: u32,
    hi: u32,
    frac: f32,
}

fn percentile_rank(n: u32, p: u32) -> Rank {
    let num = p * (n - 1u);
    let lo = num / 100u;
    return Rank(lo, min(lo + 1u, n - 1u), f32(num % 100u) / 100.0);
}

// `kpi::percentile` from the values at its two ranks.
fn percentile(r: Rank, at_lo: f32, at_hi: f32) -> f32 {
    return at_lo + r.frac * (at_hi - at_lo);
}

// (5th, 50th) percentile of the rates at base .. base + n, reordering them: the median's
// rank is selected first, then the 5th's among the values below it. A rank's successor is
// the smallest value after it (below the median's rank for the 5th, whose successor is at
// most the median).
fn percentiles(base: u32, n: u32) -> vec2<f32> {
    if n == 0u {
        return vec2<f32>(0.0, 0.0);
    }
    let r50 = percentile_rank(n, 50u);
    let r5 = percentile_rank(n, 5u);
    let a50 = select_rank(base, 0u, n - 1u, r50.lo);
    var b50 = a50;
    if r50.hi > r50.lo {
        b50 = min_of(base, r50.hi, n - 1u);
    }
    var a5 = a50;
    var b5 = b50;
    if r5.lo < r50.lo {
        a5 = select_rank(base, 0u, r50.lo - 1u, r5.lo);
        b5 = min_of(base, r5.hi, r50.lo);
    }
    return vec2<f32>(percentile(r5, a5, b5), percentile(r50, a50, b50));
}

// Kahan summation: mean_dl_all sums thousands of rates of very different sizes.
struct Kahan {
    sum: f32,
    c: f32,
}

fn kahan_add(k: Kahan, x: f32) -> Kahan {
    let y = x - k.c;
    let t = k.sum + y;
    return Kahan(t, (t - k.sum) - y);
}
