//! Bounded memory: what a command will hold, estimated from the scenario and its options
//! before any work, and refused with the estimate and the field responsible when it exceeds
//! the limit (`--memory-limit`, default the tightest of the machine's limits,
//! `machine_limits`).
//!
//! An estimate counts the large allocations whose sizes the inputs fix — the phase's users
//! and gains, the candidates' pair sums, KPI rows, tables, training curves, networks — from
//! the sizes of the types that hold them; smaller and data-dependent ones (the lists of users
//! a candidate can take, their pairwise overlaps, buffers of a few MB) are left out, so an
//! estimate is a lower bound of the peak. Units: bytes.

pub use crate::bytes::human;
use crate::error::{Error, Result};
use crate::kpi::PlacementKpis;
use crate::layout::{MAX_MACRO, PAPER_UAVS as UAVS, SECTORS};
use crate::mobility::User;
use crate::phase::gains::{MACRO_ROW, UAV_ROW};
use crate::placement::Placements;
use crate::scenario::Scenario;
use crate::table::sink::Output;
use crate::table::TableRow;

/// The default limit as a fraction of the machine's memory (`MemTotal` of /proc/meminfo):
/// half, leaving the rest to the system, page cache and other jobs.
pub const DEFAULT_FRACTION: f64 = 0.5;

/// The default limit where /proc/meminfo cannot be read: 8 GiB.
pub const FALLBACK_LIMIT: u64 = 8 << 30;

/// One large allocation of an estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The input that sets its size: a scenario field, `[candidates]`, an option.
    pub field: String,
    /// What it is, with the arithmetic.
    pub what: String,
    pub bytes: u64,
}

/// What a command will hold at its peak.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub command: String,
    pub parts: Vec<Part>,
}

/// The memory limit and where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub bytes: u64,
    pub source: String,
}

/// u128 products, saturated to u64.
fn sat(x: u128) -> u64 {
    x.min(u64::MAX as u128) as u64
}

fn part(field: &str, what: String, bytes: u128) -> Part {
    Part {
        field: field.into(),
        what,
        bytes: sat(bytes),
    }
}

/// Parses a size: bytes, or a number with K, M, G or T (powers of 1024; "8G", "1.5G",
/// "512MiB", "100000000").
pub fn parse_bytes(s: &str) -> Result<u64> {
    let bad = || {
        Error::Invalid(format!(
            "--memory-limit {s:?}: expected bytes or a size like 512M, 8G, 1.5T (K, M, G, T are powers of 1024)"
        ))
    };
    let t = s.trim();
    let lower = t.to_ascii_lowercase();
    let body = lower
        .strip_suffix("ib")
        .or_else(|| lower.strip_suffix('b'))
        .unwrap_or(&lower);
    let (num, mul) = match body.chars().last() {
        Some('k') => (&body[..body.len() - 1], 1u64 << 10),
        Some('m') => (&body[..body.len() - 1], 1 << 20),
        Some('g') => (&body[..body.len() - 1], 1 << 30),
        Some('t') => (&body[..body.len() - 1], 1 << 40),
        _ => (body, 1),
    };
    let v: f64 = num.trim().parse().map_err(|_| bad())?;
    let bytes = v * mul as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(bad());
    }
    Ok(bytes as u64)
}

/// `MemTotal` of a /proc/meminfo text [bytes].
pub fn mem_total(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The limit: `--memory-limit` when given, else the smallest of the machine's limits
/// (`machine_limits`) less what the process already holds, else `FALLBACK_LIMIT`.
pub fn limit(flag: Option<&str>) -> Result<Limit> {
    if let Some(f) = flag {
        return Ok(Limit {
            bytes: parse_bytes(f)?,
            source: format!("--memory-limit {f}"),
        });
    }
    Ok(machine_limits(&read_proc)
        .into_iter()
        .min_by_key(|l| l.bytes)
        .unwrap_or(Limit {
            bytes: FALLBACK_LIMIT,
            source: "the default where /proc/meminfo cannot be read".into(),
        }))
}

/// A file under /proc or /sys as text, `None` where it cannot be read.
fn read_proc(path: &str) -> Option<String> {
    std::fs::read_to_string(path).ok()
}

/// Address space a process needs beyond its estimate under an RLIMIT_AS [bytes]: glibc
/// reserves up to 64 MiB of arena per thread and each thread a stack, address space the
/// estimates (of allocations) do not count.
pub const ADDRESS_SPACE_PER_THREAD: u64 = 72 << 20;

/// Every limit the machine puts on this process, each less what the process (or its
/// cgroup) already holds: `DEFAULT_FRACTION` of `MemTotal` less VmRSS; RLIMIT_AS
/// (/proc/self/limits) less VmSize and `ADDRESS_SPACE_PER_THREAD` per rayon thread; the
/// cgroup's `memory.max` (v2) or `memory.limit_in_bytes` (v1), the smallest along its path,
/// less its usage. `read` gives a file's text (a parameter so that tests can give any).
pub fn machine_limits(read: &dyn Fn(&str) -> Option<String>) -> Vec<Limit> {
    let status = read("/proc/self/status").unwrap_or_default();
    let held = |key: &str| status_bytes(&status, key).unwrap_or(0);
    let mut out = Vec::new();
    if let Some(t) = read("/proc/meminfo").as_deref().and_then(mem_total) {
        out.push(Limit {
            bytes: ((t as f64 * DEFAULT_FRACTION) as u64).saturating_sub(held("VmRSS:")),
            source: format!(
                "the default, half of this machine's {} (MemTotal) less the {} this process holds",
                human(t),
                human(held("VmRSS:"))
            ),
        });
    }
    if let Some(a) = read("/proc/self/limits")
        .as_deref()
        .and_then(address_space_limit)
    {
        let threads = rayon::current_num_threads() as u64 + 1;
        let reserve = held("VmSize:") + threads * ADDRESS_SPACE_PER_THREAD;
        out.push(Limit {
            bytes: a.saturating_sub(reserve),
            source: format!(
                "RLIMIT_AS (ulimit -v) of {} less the {} of address space this process and its {threads} threads hold",
                human(a),
                human(reserve)
            ),
        });
    }
    if let Some((max, used, file)) = cgroup_limit(read) {
        out.push(Limit {
            bytes: max.saturating_sub(used),
            source: format!(
                "the cgroup's {file} of {} less the {} it holds",
                human(max),
                human(used)
            ),
        });
    }
    out
}

/// A `Key:  123 kB` line of /proc/self/status [bytes].
pub fn status_bytes(status: &str, key: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The soft "Max address space" of a /proc/self/limits text [bytes]; `None` if unlimited.
pub fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The tightest memory limit of this process's cgroup and its ancestors, with the usage of
/// the cgroup itself and the file's name: v2 (`0::/path` in /proc/self/cgroup,
/// `memory.max` / `memory.current`) or v1 (the `memory` controller,
/// `memory.limit_in_bytes` / `memory.usage_in_bytes`). "max" and v1's near-2⁶³ values mean
/// no limit.
pub fn cgroup_limit(read: &dyn Fn(&str) -> Option<String>) -> Option<(u64, u64, &'static str)> {
    let cgroups = read("/proc/self/cgroup")?;
    let (root, path, max_file, used_file) = cgroups.lines().find_map(|l| {
        let mut f = l.splitn(3, ':');
        let (_, ctrl, path) = (f.next()?, f.next()?, f.next()?);
        if ctrl.split(',').any(|c| c == "memory") {
            let v1 = ("/sys/fs/cgroup/memory", path, "memory.limit_in_bytes");
            Some((v1.0, v1.1, v1.2, "memory.usage_in_bytes"))
        } else if ctrl.is_empty() && l.starts_with("0::") {
            Some(("/sys/fs/cgroup", path, "memory.max", "memory.current"))
        } else {
            None
        }
    })?;
    let value = |dir: &str, file: &str| -> Option<u64> {
        let t = read(&format!("{root}{dir}/{file}"))?;
        t.trim().parse().ok().filter(|v| *v < (1u64 << 62))
    };
    let mut dirs = vec![path.trim_end_matches('/').to_string()];
    while let Some((parent, _)) = dirs.last().unwrap().rsplit_once('/') {
        dirs.push(parent.to_string());
    }
    let max = dirs.iter().filter_map(|d| value(d, max_file)).min()?;
    let used = value(dirs[0].as_str(), used_file).unwrap_or(0);
    Some((max, used, max_file))
}

impl Estimate {
    pub fn total(&self) -> u64 {
        sat(self.parts.iter().map(|p| p.bytes as u128).sum())
    }

    /// Fails when the estimate exceeds `limit`, naming the largest part's field and its
    /// arithmetic, the total and the limit.
    pub fn check(&self, limit: &Limit) -> Result<()> {
        let total = self.total();
        if total <= limit.bytes {
            return Ok(());
        }
        let big = self
            .parts
            .iter()
            .max_by_key(|p| p.bytes)
            .expect("an estimate over the limit has parts");
        Err(Error::Invalid(format!(
            "{}: {} would hold about {}, more than the memory limit of {} ({}); the largest part, set by `{}`: {} = {}. Reduce it, or raise the limit with --memory-limit",
            big.field,
            self.command,
            human(total),
            human(limit.bytes),
            limit.source,
            big.field,
            big.what,
            human(big.bytes)
        )))
    }
}

/// Candidates of all UAVs together, without building them when the grids are huge: an upper
/// bound (every grid point × every height) when the product exceeds `EXACT_UP_TO`.
pub fn candidates(s: &Scenario) -> u128 {
    uav_candidates(s).iter().sum()
}

/// Each UAV's candidate count: exact (after the separation rule) up to `EXACT_UP_TO`
/// candidates in all, else its grid's bound.
fn uav_candidates(s: &Scenario) -> Vec<u128> {
    let k = s.candidates.uavs();
    let bound: Vec<u128> = (0..k).map(|m| grid_points(s, m)).collect();
    if bound.iter().sum::<u128>() <= EXACT_UP_TO {
        Placements::new(s)
            .counts()
            .iter()
            .map(|&n| n as u128)
            .collect()
    } else {
        bound
    }
}

/// Ordered pairs of candidates of different UAVs (`cand_sums::PairIndex`), as `candidates`
/// counts them: n² − Σ n_m².
pub fn pairs(s: &Scenario) -> u128 {
    let n = uav_candidates(s);
    let all: u128 = n.iter().sum();
    all * all - n.iter().map(|n| n * n).sum::<u128>()
}

/// Largest candidate count `candidates` enumerates exactly.
const EXACT_UP_TO: u128 = 1 << 22;

/// Placements (product of the candidate counts), as `candidates` counts them.
pub fn placements(s: &Scenario) -> u128 {
    let k = s.candidates.uavs();
    let bound: u128 = (0..k).map(|m| grid_points(s, m)).sum();
    if bound <= EXACT_UP_TO {
        let counts = Placements::new(s).counts();
        counts.iter().map(|&n| n as u128).product()
    } else {
        (0..k).map(|m| grid_points(s, m)).product()
    }
}

/// UAV `m`'s grid points × heights: its candidate count before the separation rule.
fn grid_points(s: &Scenario, m: usize) -> u128 {
    let (g, c) = (s.candidates.grid(m), &s.candidates);
    let tilts = g.downtilt_deg.as_ref().map_or(1, Vec::len) as u128;
    g.ground_len() as u128 * c.z_m.len() as u128 * tilts
}

/// Bytes per user of `PhaseGains` and `User`: the user itself, eight per-user rows of 4-8
/// bytes (region, best macro, RSRP, gains, SINR, powers), the `MACRO_ROW`-wide row of macro
/// gains `g_um` and its transpose `g_mu`.
pub const PER_USER: u128 =
    size_of::<User>() as u128 + 4 + 4 + 6 * 8 + 8 * (MACRO_ROW + MAX_MACRO) as u128;

/// Bytes per (user, candidate) of `PhaseGains`: the sector gains `g_au` and their by-user copy
/// `g_ua` (`UAV_ROW` wide), the best sector's gain, the best sector (u32), UL power and RSRP.
pub const PER_USER_CANDIDATE: u128 = 8 * SECTORS as u128 + 8 * UAV_ROW as u128 + 8 + 4 + 8 + 8;

/// Bytes per pair of candidates of `CandidateSums`: UL moves per sector (f64), the overlap
/// index (two u32), and the candidates' rows of UL moves held again while they are gathered.
pub const PER_PAIR: u128 = 8 * SECTORS as u128 + 8 + 8 * SECTORS as u128;

/// What a phase holds before its first placement: users and gains, the candidates' pair
/// sums, and per thread the evaluation scratch (about 40 f64 rows over the users).
pub fn phase(s: &Scenario) -> Vec<Part> {
    let u = s.users.count as u128;
    let (k, pairs) = (candidates(s), pairs(s));
    let threads = rayon::current_num_threads() as u128;
    vec![
        part(
            "users.count",
            format!("{u} users × {PER_USER} B (users, their macro gains and rows) + {threads} threads × {u} users × 320 B of scratch"),
            u * PER_USER + threads * u * 320,
        ),
        part(
            "users.count",
            format!("the gains of {u} users × {k} candidates × {PER_USER_CANDIDATE} B"),
            u * k * PER_USER_CANDIDATE,
        ),
        part(
            "[candidates]",
            format!("the pair sums of candidates of different UAVs, {pairs} pairs × {PER_PAIR} B"),
            pairs * PER_PAIR,
        ),
    ]
    .into_iter()
    .chain(traffic(s, threads))
    .collect()
}

/// With dynamic traffic (docs/TRAFFIC.md): the phase's arrivals of every sequence (8 B each,
/// as expected from the rate) and per thread a placement's network (`traffic::Network`, 8 B per cell and user)
/// and slot rows (about 8 rows of 8 B per user).
fn traffic(s: &Scenario, threads: u128) -> Option<Part> {
    let t = &s.traffic;
    if !t.is_dynamic() {
        return None;
    }
    let u = s.users.count as u128;
    let arrivals = (t.seeds as f64 * t.expected_arrivals(s.users.count)).ceil() as u128;
    let cells = (MAX_MACRO + SECTORS * s.candidates.uavs()) as u128;
    Some(part(
        "traffic.arrival_rate_per_s",
        format!("{arrivals} arrivals × 8 B + {threads} threads × {u} users × ({cells} cells + 8) × 8 B of slot rows"),
        arrivals * 8 + threads * u * (cells + 8) * 8,
    ))
}

/// Bytes of one `PlacementKpis`.
pub const KPI_ROW: u128 = size_of::<PlacementKpis>() as u128;
/// Bytes of one `TableRow` in memory.
pub const TABLE_ROW: u128 = size_of::<TableRow>() as u128;

/// Pass-1 bytes of `table` for `n` placements: one chunk of KPI rows, or all of them when
/// they are kept in memory (`keep`).
pub fn table_rows(n: u128, chunk: usize, keep: bool) -> Part {
    if keep {
        part(
            "[candidates]",
            format!("{n} placements' KPI rows × {KPI_ROW} B, kept in memory for pass 2"),
            n * KPI_ROW,
        )
    } else {
        let c = n.min(chunk as u128);
        part(
            "[candidates]",
            format!("a chunk of {c} KPI rows × {KPI_ROW} B (the rest spilled to disk)"),
            c * KPI_ROW,
        )
    }
}

/// The output of pass 2: the K best rows for `--top K`, else a Parquet row group or a CSV
/// row at a time.
pub fn table_output(out: Output) -> Part {
    match out {
        Output::Top(k, _) => part(
            "--top",
            format!("the {k} best rows × {TABLE_ROW} B"),
            k as u128 * (TABLE_ROW + 16),
        ),
        Output::Full(_) => part(
            "--format",
            "a Parquet row group of 65536 rows × 49 columns × 8 B, twice (columns, encoded)".into(),
            2 * 65536 * 49 * 8,
        ),
    }
}

/// `skyhaul table`: a phase at a time — its gains, pass 1's rows, pass 2's output.
pub fn table(s: &Scenario, out: Output, chunk: usize, keep: bool) -> Estimate {
    let mut parts = phase(s);
    parts.push(table_rows(placements(s), chunk, keep));
    parts.push(table_output(out));
    Estimate {
        command: "table".into(),
        parts,
    }
}

/// `skyhaul study heights`: one table at a time as `table --top` makes it (`out`), or, when
/// it holds more, one of the common-height sub-grids `sub` (each with the downtilt axis) at
/// a time, its gains and a chunk of its KPI rows: the study builds one after the other and
/// keeps only their best rows.
pub fn study_heights(s: &Scenario, out: Output, chunk: usize, sub: &[Scenario]) -> Estimate {
    let mut parts = table(s, out, chunk, false).parts;
    for g in sub {
        let mut p = phase(g);
        p.push(table_rows(placements(g), chunk, false));
        let total: u128 = p.iter().map(|x| x.bytes as u128).sum();
        if total > parts.iter().map(|x| x.bytes as u128).sum() {
            parts = p;
        }
    }
    Estimate {
        command: "study heights".into(),
        parts,
    }
}

/// The budget pass 1 may keep KPI rows in: the limit less the rest of `table`'s estimate.
pub fn keep_budget(s: &Scenario, out: Output, chunk: usize, limit: &Limit) -> u64 {
    let rest = table(s, out, chunk, false).total();
    limit.bytes.saturating_sub(rest)
}

/// Tables of `phases` phases held in memory (`reproduce`, `train`): every row of each, and
/// the KPIs of a phase while its rows are made.
pub fn tables_in_memory(s: &Scenario, phases: usize) -> Part {
    let n = placements(s);
    part(
        "[candidates]",
        format!("{phases} tables of {n} placements × {TABLE_ROW} B held in memory, and one phase's KPIs × {KPI_ROW} B"),
        phases as u128 * n * TABLE_ROW + n * KPI_ROW,
    )
}

/// What a table built in memory holds (Python's `build_table`): the phase and its rows.
pub fn in_memory_table(s: &Scenario) -> Estimate {
    let mut parts = phase(s);
    parts.push(tables_in_memory(s, 1));
    Estimate {
        command: "build_table".into(),
        parts,
    }
}

/// Parameters of a fully connected network of layer widths `sizes` (weights and biases).
pub fn network_params(sizes: &[usize]) -> u128 {
    sizes
        .windows(2)
        .map(|w| (w[0] as u128 + 1) * w[1] as u128)
        .sum()
}

/// Moves per UAV (`agents::env::MOVES`).
const MOVES: usize = 27;

/// Training: every curve row of every seed and method (`agents::curves::CurveRow`, held until
/// written), and per running job its networks — at most `UAVS` DQNs of at most 3·UAVS inputs
/// and UAVS·27 outputs (CRL's), each online, target, gradient and Adam's two moments — and
/// their replay buffers.
pub fn training(s: &Scenario, methods: usize, seeds: usize, phases: usize) -> Vec<Part> {
    let a = &s.agents;
    let iterations = a.train_iterations as u128
        + (phases as u128).saturating_sub(1) * a.validation_iterations as u128;
    let row = size_of::<crate::agents::curves::CurveRow>() as u128;
    let jobs = methods as u128 * seeds as u128;
    let running = jobs.min(rayon::current_num_threads() as u128);
    let mut sizes = vec![3 * UAVS];
    sizes.extend(&a.hidden);
    sizes.push(UAVS * MOVES);
    let params = network_params(&sizes);
    // A transition: two states of 3·UAVS f64, UAVS actions, two rewards, three Vec headers.
    let transition = (2 * 3 * UAVS * 8 + UAVS * 8 + 16 + 3 * 24) as u128;
    // Named after the larger factor: the one out of scale.
    let field = if seeds as u128 > iterations {
        "--seeds"
    } else {
        "agents.train_iterations"
    };
    vec![
        part(
            field,
            format!(
                "the training curves: --seeds {seeds} × {methods} methods × {iterations} iterations (agents.train_iterations + {} × agents.validation_iterations) × {row} B",
                phases.saturating_sub(1)
            ),
            jobs * iterations * row + jobs * 64,
        ),
        part(
            "agents.hidden",
            format!(
                "{running} runs at once × {UAVS} networks {sizes:?} × {params} parameters × 5 copies × 8 B"
            ),
            running * UAVS as u128 * params * 5 * 8,
        ),
        part(
            "agents.replay_capacity",
            format!(
                "{running} runs at once × {UAVS} replay buffers × {} transitions × {transition} B",
                a.replay_capacity
            ),
            running * UAVS as u128 * a.replay_capacity as u128 * transition,
        ),
    ]
}

/// `skyhaul train`: the tables of every phase in memory, then the training.
pub fn train(s: &Scenario, methods: usize, seeds: usize) -> Estimate {
    let phases = s.phases.count;
    let mut parts = vec![tables_in_memory(s, phases)];
    parts.extend(training(s, methods, seeds, phases));
    Estimate {
        command: "train".into(),
        parts,
    }
}

/// `skyhaul reproduce`: a phase's gains while the tables are built in memory, then training.
pub fn reproduce(s: &Scenario, methods: usize, seeds: usize) -> Estimate {
    let phases = s.phases.count;
    let mut parts = phase(s);
    parts.push(tables_in_memory(s, phases));
    parts.extend(training(s, methods, seeds, phases));
    Estimate {
        command: "reproduce".into(),
        parts,
    }
}

/// `skyhaul bench`: a phase's gains and every placement's KPIs of one run.
pub fn bench(s: &Scenario) -> Estimate {
    let mut parts = phase(s);
    let n = placements(s);
    parts.push(part(
        "[candidates]",
        format!("{n} placements' KPI rows × {KPI_ROW} B of one run"),
        n * KPI_ROW,
    ));
    Estimate {
        command: "bench".into(),
        parts,
    }
}

/// `skyhaul scenario export`: a phase's users and their rows.
pub fn export(s: &Scenario) -> Estimate {
    let u = s.users.count as u128;
    Estimate {
        command: "scenario export".into(),
        parts: vec![part(
            "users.count",
            format!(
                "{u} users × {} B, and their CSV fields × 200 B",
                size_of::<User>()
            ),
            u * (size_of::<User>() as u128 + 200),
        )],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_powers_of_1024() {
        assert_eq!(parse_bytes("100").unwrap(), 100);
        assert_eq!(parse_bytes("8G").unwrap(), 8 * 1024 * 1024 * 1024);
        assert_eq!(parse_bytes("512MiB").unwrap(), 512 * 1024 * 1024);
        assert_eq!(parse_bytes("1.5k").unwrap(), 1536);
        assert_eq!(parse_bytes("2T").unwrap(), 2 << 40);
        for bad in ["", "G", "-1G", "0", "1e400", "8X", "nan"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    /// A fake /proc and /sys: `files` as (path, text).
    fn fake(files: &'static [(&'static str, &'static str)]) -> impl Fn(&str) -> Option<String> {
        move |p: &str| {
            files
                .iter()
                .find(|(f, _)| *f == p)
                .map(|(_, t)| t.to_string())
        }
    }

    const STATUS: (&str, &str) = (
        "/proc/self/status",
        "Name: skyhaul\nVmSize:   102400 kB\nVmRSS:     10240 kB\n",
    );

    const LIMITS: &str = "Limit                     Soft Limit           Hard Limit           Units\nMax address space         4294967296           unlimited            bytes\n";

    #[test]
    fn the_tightest_machine_limit_applies_less_what_is_held() {
        const FILES: &[(&str, &str)] = &[
            ("/proc/meminfo", "MemTotal:  16777216 kB\n"),
            STATUS,
            ("/proc/self/limits", LIMITS),
            ("/proc/self/cgroup", "0::/jobs/42\n"),
            ("/sys/fs/cgroup/jobs/42/memory.max", "max\n"),
            ("/sys/fs/cgroup/jobs/memory.max", "2147483648\n"),
            ("/sys/fs/cgroup/jobs/42/memory.current", "104857600\n"),
        ];
        let read = fake(FILES);
        let got = machine_limits(&read);
        assert_eq!(got.len(), 3);
        // Half of 16 GiB less 10 MiB resident.
        assert_eq!(got[0].bytes, (8 << 30) - (10 << 20));
        // 4 GiB less 100 MiB of address space and the threads' reserve.
        let threads = rayon::current_num_threads() as u64 + 1;
        let as_ = (4u64 << 30) - (100 << 20) - threads * ADDRESS_SPACE_PER_THREAD;
        assert_eq!(got[1].bytes, as_);
        assert!(got[1].source.contains("RLIMIT_AS"), "{}", got[1].source);
        // The parent's 2 GiB (the job's own is "max") less the job's 100 MiB.
        assert_eq!(got[2].bytes, (2 << 30) - (100 << 20));
        assert!(got[2].source.contains("memory.max"), "{}", got[2].source);
    }

    #[test]
    fn cgroup_v1_and_unlimited_values() {
        let read = fake(&[
            ("/proc/self/cgroup", "5:cpu:/\n4:memory:/batch\n0::/\n"),
            (
                "/sys/fs/cgroup/memory/batch/memory.limit_in_bytes",
                "1073741824\n",
            ),
            (
                "/sys/fs/cgroup/memory/batch/memory.usage_in_bytes",
                "1048576\n",
            ),
            (
                "/sys/fs/cgroup/memory/memory.limit_in_bytes",
                "9223372036854771712\n",
            ),
        ]);
        assert_eq!(
            cgroup_limit(&read),
            Some((1 << 30, 1 << 20, "memory.limit_in_bytes"))
        );
        // No limit anywhere: nothing; unlimited RLIMIT_AS: nothing.
        let none = fake(&[
            ("/proc/self/cgroup", "0::/\n"),
            ("/sys/fs/cgroup/memory.max", "max\n"),
        ]);
        assert_eq!(cgroup_limit(&none), None);
        assert_eq!(
            address_space_limit(
                "Max address space         unlimited            unlimited            bytes\n"
            ),
            None
        );
        assert_eq!(status_bytes(STATUS.1, "VmRSS:"), Some(10 << 20));
    }

    #[test]
    fn mem_total_is_read_in_kib() {
        let text = "MemTotal:       24574432 kB\nMemFree:         1000 kB\n";
        assert_eq!(mem_total(text), Some(24574432 * 1024));
        assert_eq!(mem_total("MemFree: 1 kB\n"), None);
    }

    #[test]
    fn per_item_sizes_are_the_hand_counts() {
        // User: id (8) + position (3 × 8) + region (4, padded to 8) + Option<usize> (16).
        assert_eq!(size_of::<User>(), 56);
        // 56 + region 4 + best macro 4 + six f64 rows 48 + g_um 24 × 8 + g_mu 21 × 8.
        assert_eq!(PER_USER, 56 + 4 + 4 + 48 + 192 + 168);
        // g_au 3 × 8 + g_ua 4 × 8 + best gain 8 + best sector 4 + UL power 8 + RSRP 8.
        assert_eq!(PER_USER_CANDIDATE, 24 + 32 + 8 + 4 + 8 + 8);
        // 6 · 4 Kpis of f64 (192) + two per-UAV rows of `MAX_UAVS` f64 and their count
        // (2 · 72) + `MAX_UAVS` donors u32 and their count (36) + 2 means (16), padded to 8.
        assert_eq!(KPI_ROW, 192 + 144 + 36 + 16 + 4);
        // index 8 + positions (`MAX_UAVS` · 24 and the count, 200) + KPIs 392 + reward 8 +
        // m 24.
        assert_eq!(TABLE_ROW, 8 + 200 + 392 + 8 + 24);
    }

    #[test]
    fn the_paper_phase_is_counted_by_hand() {
        let s = Scenario::paper();
        // 26 + 26 + 28 candidates, 500 users.
        assert_eq!(candidates(&s), 80);
        assert_eq!(placements(&s), 18928);
        let t = rayon::current_num_threads() as u64;
        let p = phase(&s);
        assert_eq!(p[0].bytes, 500 * 472 + t * 500 * 320);
        assert_eq!(p[1].bytes, 500 * 80 * 84);
        // Pairs of candidates of different UAVs: 80² − (26² + 26² + 28²).
        assert_eq!(pairs(&s), 4264);
        assert_eq!(p[2].bytes, 4264 * 56);
        let e = table(&s, Output::Full(crate::table::Format::Csv), 1 << 18, true);
        assert_eq!(e.parts[3].bytes, 18928 * 392);
    }

    #[test]
    fn networks_are_counted_by_hand() {
        // (9 + 1)·16 + (16 + 1)·16 + (16 + 1)·81
        assert_eq!(network_params(&[9, 16, 16, 81]), 160 + 272 + 1377);
        let mut s = Scenario::paper();
        s.agents.hidden = vec![100_000, 100_000];
        let p = training(&s, 6, 10, 6);
        let params = 10 * 100_000 + 100_001 * 100_000 + 100_001 * 81;
        let running = 60.min(rayon::current_num_threads() as u64);
        assert_eq!(p[1].bytes, running * 3 * params * 5 * 8);
    }

    #[test]
    fn huge_inputs_are_refused_with_the_field_and_the_estimate() {
        let limit = Limit {
            bytes: 8 << 30,
            source: "test".into(),
        };
        let mut s = Scenario::paper();
        s.users.count = 1_000_000_000;
        let e = table(&s, Output::Full(crate::table::Format::Csv), 1 << 18, false);
        let err = e.check(&limit).unwrap_err().to_string();
        assert!(
            err.starts_with("users.count: table would hold about"),
            "{err}"
        );
        assert!(err.contains(&human(e.total())), "{err}");
        let mut s = Scenario::paper();
        s.agents.train_iterations = 1_000_000_000_000;
        let err = train(&s, 6, 10).check(&limit).unwrap_err().to_string();
        assert!(err.contains("agents.train_iterations"), "{err}");
        // The paper's own commands fit easily.
        let s = Scenario::paper();
        assert!(train(&s, 6, 10).check(&limit).is_ok());
        assert!(reproduce(&s, 6, 10).check(&limit).is_ok());
        assert!(
            table(&s, Output::Full(crate::table::Format::Csv), 1 << 18, true)
                .check(&limit)
                .is_ok()
        );
    }
}
