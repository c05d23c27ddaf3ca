//! The texts of a reproduction: `report.md` and the summary printed on stdout, and how
//! both print a measured number.

use std::fmt;

use super::figures::FIGURES;
use super::summary::{Claim, Measured, ReproduceSummary};
use crate::agents::{Method, TrainReport};
use crate::table::PhaseTable;

/// Formats a measured number as the report prints it: 4 significant digits, "n/a" for NaN.
pub fn fmt_number(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    if x.fract() == 0.0 && x.abs() < 1e7 {
        // Counts (seeds, iterations) and exact zeros read better without decimals.
        return format!("{x:.0}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 8) as usize;
    format!("{x:.digits$}")
}

/// "[lo, hi]" of a measured number, "—" when it has no interval (one seed, exact values).
pub fn interval_text(m: &Measured) -> String {
    if m.lo == m.hi || !(m.lo.is_finite() && m.hi.is_finite()) {
        "—".to_string()
    } else {
        format!("[{}, {}]", fmt_number(m.lo), fmt_number(m.hi))
    }
}

/// The markdown line of a measured number; the integration test looks for exactly this.
pub fn number_line(m: &Measured) -> String {
    format!(
        "| {} | {} | {} | {} |",
        m.name,
        fmt_number(m.value),
        interval_text(m),
        m.unit
    )
}

/// The overview-table line of a claim, linked to its section `#<id><anchor>`.
pub fn claim_line(c: &Claim, anchor: &str) -> String {
    format!(
        "| [{0}](#{0}{3}) | {1} | {2} |",
        c.id, c.headline, c.verdict, anchor
    )
}

fn short_hash(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// The summary as printed at the end of `skyhaul reproduce`.
impl fmt::Display for ReproduceSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scenario {} ({} placements, {} phases, hash {}), {} seeds",
            self.scenario_name,
            self.placements,
            self.phases,
            short_hash(&self.scenario_hash),
            self.seeds
        )?;
        writeln!(f, "tables on {} ({})", self.backend, self.adapter)?;
        for d in &self.degenerate {
            writeln!(f, "warning: {d}")?;
        }
        for s in &self.stages {
            writeln!(f, "  {:<16} {:>7.2} s", s.stage, s.seconds)?;
        }
        writeln!(f, "claims, {} preset:", self.agents_preset)?;
        for c in &self.claims {
            writeln!(f, "  {:<16} {}", c.id, c.verdict)?;
        }
        if let Some(t) = &self.tuned {
            writeln!(f, "claims, {} preset ({}/):", t.preset, t.folder.display())?;
            for c in &t.claims {
                writeln!(f, "  {:<16} {}", c.id, c.verdict)?;
            }
        }
        if let Some(fb) = &self.full_buffer_claims {
            writeln!(f, "claims, {} preset, full buffer:", self.agents_preset)?;
            for c in fb {
                writeln!(f, "  {:<16} {}", c.id, c.verdict)?;
            }
        }
        writeln!(f, "wrote {} files:", self.files.len())?;
        for p in &self.files {
            writeln!(f, "  {}", p.display())?;
        }
        Ok(())
    }
}

/// Lines of markdown, each ended by a newline.
#[derive(Default)]
struct Markdown(String);

impl Markdown {
    fn line(&mut self, t: &str) {
        self.0.push_str(t);
        self.0.push('\n');
    }
}

/// `report.md`: the claims with their numbers, Opt per phase, the figures and the run.
pub fn report_markdown(
    s: &ReproduceSummary,
    tables: &[PhaseTable],
    report: &TrainReport,
    tuned: Option<&TrainReport>,
) -> String {
    let mut o = Markdown::default();
    o.line("# skyhaul reproduction of \"5G Network on Wings\", section V");
    o.line("");
    o.line(&format!(
        "Made by `{}` at commit `{}`.",
        s.command, s.git_commit
    ));
    o.line("");
    o.line(&format!(
        "Agents: the `{}` preset (`train/`, `figures/`){}. docs/AGENTS.md says what each preset sets and why.",
        s.agents_preset,
        match &s.tuned {
            Some(t) => format!(", then the `{}` preset (`{}/`)", t.preset, t.folder.display()),
            None => String::new(),
        }
    ));
    o.line("");
    claims_section(&mut o, "Claims", &s.claims, None);
    if let Some(t) = &s.tuned {
        o.line("");
        claims_section(
            &mut o,
            &format!("Claims with the `{}` preset", t.preset),
            &t.claims,
            Some(&t.preset),
        );
    }
    if let Some(fb) = &s.full_buffer_claims {
        o.line("");
        traffic_section(&mut o, &s.claims, fb);
    }
    o.line("");
    learners_section(&mut o, &s.agents_preset, report);
    if let (Some(t), Some(r)) = (&s.tuned, tuned) {
        o.line("");
        learners_section(&mut o, &t.preset, r);
    }
    o.line("");
    opt_section(&mut o, tables, report);
    o.line("");
    figures_section(&mut o);
    o.line("");
    run_section(&mut o, s);
    o.0
}

/// With dynamic traffic: each claim's verdict and headline beside the full-buffer run's of
/// the same scenario and preset, and which verdicts change.
fn traffic_section(o: &mut Markdown, dynamic: &[Claim], full: &[Claim]) {
    o.line("## Which claims change with dynamic traffic");
    o.line("");
    o.line("The same scenario, agents and seeds with full-buffer traffic (SPEC.md 6-8): tables and training in memory, nothing written.");
    o.line("");
    o.line("| claim | full buffer | holds? | dynamic traffic | holds? | changed? |");
    o.line("|---|---|---|---|---|---|");
    let mut changed = 0;
    for d in dynamic {
        let f = full.iter().find(|f| f.id == d.id);
        let (fh, fv) = f.map_or(("-".into(), "-".into()), |f| {
            (f.headline.clone(), f.verdict.to_string())
        });
        let differs = f.is_none_or(|f| f.verdict != d.verdict);
        changed += differs as usize;
        o.line(&format!(
            "| {} | {fh} | {fv} | {} | {} | {} |",
            d.id,
            d.headline,
            d.verdict,
            if differs { "**yes**" } else { "no" }
        ));
    }
    o.line("");
    o.line(&format!(
        "{changed} of {} verdicts change with dynamic traffic.",
        dynamic.len()
    ));
}

/// The claims' overview table and a section per claim. A second preset's sections are titled
/// "<id> (<preset>)", so that their anchors ("#<id>-<preset>") differ from the first's.
fn claims_section(o: &mut Markdown, title: &str, claims: &[Claim], preset: Option<&str>) {
    let (heading, anchor) = match preset {
        Some(p) => (format!(" ({p})"), format!("-{p}")),
        None => (String::new(), String::new()),
    };
    o.line(&format!("## {title}"));
    o.line("");
    o.line("| claim | measured (95 % interval) | holds? |");
    o.line("|---|---|---|");
    for c in claims {
        o.line(&claim_line(c, &anchor));
    }
    for c in claims {
        o.line("");
        o.0.push_str(&claim_markdown(c, &heading));
    }
}

/// The section of one claim, titled "### <id><heading>": the paper's statement, how it is
/// measured, the verdict and every number; each line ended by a newline.
pub fn claim_markdown(c: &Claim, heading: &str) -> String {
    let mut o = Markdown::default();
    o.line(&format!("### {}{heading}", c.id));
    o.line("");
    o.line(&format!("**Paper:** {}", c.paper));
    o.line("");
    o.line(&format!("**Measured:** {}", c.method));
    o.line("");
    o.line(&format!("**Holds:** {}", c.verdict));
    o.line("");
    o.line("| quantity | value | 95 % interval | unit |");
    o.line("|---|---|---|---|");
    for m in &c.numbers {
        o.line(&number_line(m));
    }
    o.0
}

/// Every method's final and average R / Opt per phase, with the eq.-10 ceiling beside them:
/// what a perfect optimiser of eq. 10 would hold, so that a learner of eq. 10 is read against
/// what its objective allows.
fn learners_section(o: &mut Markdown, preset: &str, report: &TrainReport) {
    o.line(&format!("## Learners per phase, `{preset}` preset"));
    o.line("");
    o.line("Final R / Opt (mean over seeds) and R / Opt averaged over the phase; the eq.-10 ceiling is R / Opt at the placement that maximises eq. 10 over the table.");
    o.line("");
    let names: Vec<String> = report
        .methods
        .iter()
        .map(|m| m.method.to_string())
        .collect();
    o.line(&format!(
        "| phase | Opt | eq.-10 ceiling | {} |",
        names.join(" | ")
    ));
    o.line(&format!("|---|---|---|{}", "---|".repeat(names.len())));
    for (p, opt) in report.opt_reward.iter().enumerate() {
        let cells: Vec<String> = report
            .methods
            .iter()
            .map(|m| {
                let s = &m.phases[p];
                format!(
                    "{:.3} / {:.3}",
                    s.final_ratio,
                    s.average_mean / s.opt_reward
                )
            })
            .collect();
        o.line(&format!(
            "| {p} | {} | {:.3} | {} |",
            fmt_number(*opt),
            report.ceiling_ratio[p],
            cells.join(" | ")
        ));
    }
    climb_table(o, report, &names);
}

/// Per phase and method: the seeds that end within 6 % of Opt against those that start where
/// climbing alone leads there (`agents::climb`), so that a miss reads as the landscape's or
/// the learner's.
fn climb_table(o: &mut Markdown, report: &TrainReport, names: &[String]) {
    o.line("");
    o.line("Seeds ending within 6 % of Opt / seeds starting the phase where the steepest ascent of R in single moves ends within 6 % of Opt; \"climb\" is the share of all placements from which it does.");
    o.line("");
    o.line(&format!("| phase | climb | {} |", names.join(" | ")));
    o.line(&format!("|---|---|{}", "---|".repeat(names.len())));
    for (p, share) in report.climb_share.iter().enumerate() {
        let cells: Vec<String> = report
            .methods
            .iter()
            .map(|m| {
                format!(
                    "{} / {}",
                    m.phases[p].near_opt_seeds, m.phases[p].climb_seeds
                )
            })
            .collect();
        o.line(&format!("| {p} | {share:.3} | {} |", cells.join(" | ")));
    }
}

fn opt_section(o: &mut Markdown, tables: &[PhaseTable], report: &TrainReport) {
    o.line("## Opt and reference cases per phase");
    o.line("");
    o.line("| phase | Opt placement | Opt reward | DecRL-AE&VAS average reward | 6 macro DL drop | 7 macro DL drop | Opt DL drop |");
    o.line("|---|---|---|---|---|---|---|");
    let decrl = report.method(Method::DecrlAeVas);
    for t in tables {
        let m = &t.meta;
        let avg = decrl
            .map(|d| fmt_number(d.phases[m.phase].average_mean))
            .unwrap_or_default();
        o.line(&format!(
            "| {} | #{} | {} | {} | {} | {} | {} |",
            m.phase,
            m.opt.index,
            fmt_number(m.opt.reward),
            avg,
            fmt_number(m.reference.six_macro.mc.drop_dl),
            fmt_number(m.reference.seven_macro.mc.drop_dl),
            fmt_number(m.opt.kpi.mc.drop_dl)
        ));
    }
}

fn figures_section(o: &mut Markdown) {
    o.line("## Figures");
    o.line("");
    for f in &FIGURES {
        let stem = f.stem;
        o.line(&format!(
            "- `figures/{stem}.svg` / `.png` / `.csv` — {}",
            f.shows
        ));
        o.line(&format!("  ![{stem}](figures/{stem}.png)"));
    }
}

fn run_section(o: &mut Markdown, s: &ReproduceSummary) {
    o.line("## This run");
    o.line("");
    o.line(&format!(
        "- scenario `{}`, hash `{}`",
        s.scenario_name, s.scenario_hash
    ));
    o.line(&format!(
        "- {} placements, {} phases, iterations per phase {:?}, {} seeds per method",
        s.placements, s.phases, s.iterations, s.seeds
    ));
    o.line(&format!(
        "- tables on backend `{}` ({})",
        s.backend, s.adapter
    ));
    for f in &s.fallbacks {
        o.line(&format!("- fallback: {f}"));
    }
    for d in &s.degenerate {
        o.line(&format!("- warning: {d}"));
    }
    o.line(&format!("- command: `{}`", s.command));
    o.line(&format!("- git commit: `{}`", s.git_commit));
    o.line("");
    o.line("| stage | wall time [s] |");
    o.line("|---|---|");
    for st in &s.stages {
        o.line(&format!("| {} | {:.2} |", st.stage, st.seconds));
    }
    o.line(&format!(
        "| total | {:.2} |",
        s.stages.iter().map(|x| x.seconds).sum::<f64>()
    ));
    o.line("");
    o.line("Intervals are 95 % Student-t intervals of the mean over seeds. Every number above is also in `summary.json`; the per-phase summaries are in `train/<method>-summary.csv`.");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_four_significant_digits() {
        assert_eq!(fmt_number(0.85631), "0.8563");
        assert_eq!(fmt_number(123.456), "123.5");
        assert_eq!(fmt_number(-5.0), "-5");
        assert_eq!(fmt_number(-5.25), "-5.250");
        assert_eq!(fmt_number(0.0), "0");
        assert_eq!(fmt_number(f64::NAN), "n/a");
    }
}
