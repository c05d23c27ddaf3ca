//! Writing a training to files: every method's curves and summary CSVs and
//! `train-report.json` (`write_training`), each file atomically:
//! - `<method>-curves.csv`: seed, phase, iteration, reward (R of the placement held, for
//!   every method), agent1_reward..agent3_reward, epsilon (empty for the non-learning
//!   baselines), placement, best_reward, best_placement (`CurveRow::best`);
//! - `<method>-summary.csv`: one row per phase (see `PhaseSummary`);
//! - `train-report.json`: the `TrainReport`.
//!
//! NaN (an ε of a search, a 95 % crossing no seed reached) is written as an empty field.

use std::path::{Path, PathBuf};

use super::curves::SeedRun;
use super::scoring::PhaseSummary;
use super::train::Training;
use crate::error::Result;
use crate::io::write_atomic;

/// Writes `training` into `dir`: every method's curves and summary, then
/// `train-report.json`, each atomically. Returns the paths in the order written.
pub fn write_training(dir: &Path, training: &Training) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (runs, report) in training.runs.iter().zip(&training.report.methods) {
        let curves = dir.join(format!("{}-curves.csv", runs.method.name()));
        write_curves(&curves, &runs.seeds)?;
        files.push(curves);
        let summary = dir.join(format!("{}-summary.csv", runs.method.name()));
        write_summary(&summary, &report.phases)?;
        files.push(summary);
    }
    let json = dir.join("train-report.json");
    write_atomic(&json, |w| {
        serde_json::to_writer(&mut *w, &training.report)?;
        writeln!(w)
    })?;
    files.push(json);
    Ok(files)
}

/// `x` as the files write it: empty for NaN.
fn fmt_opt(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        x.to_string()
    }
}

/// Every row of `seeds` (in seed order) into `path`: the curves file.
fn write_curves(path: &Path, seeds: &[SeedRun]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "seed",
            "phase",
            "iteration",
            "reward",
            "agent1_reward",
            "agent2_reward",
            "agent3_reward",
            "epsilon",
            "placement",
            "best_reward",
            "best_placement",
        ])?;
        for row in seeds.iter().flat_map(|r| &r.rows) {
            let r = &row.record;
            let mut rec = vec![
                row.seed.to_string(),
                row.phase.to_string(),
                row.iteration.to_string(),
            ];
            rec.push(r.obs.reward.to_string());
            rec.extend(r.agent_rewards.iter().map(|x| x.to_string()));
            rec.push(fmt_opt(r.epsilon));
            rec.push(r.obs.index.to_string());
            rec.push(row.best.reward.to_string());
            rec.push(row.best.index.to_string());
            c.write_record(rec)?;
        }
        c.flush()
    })
}

/// One row per phase of `phases` into `path`: the summary file.
fn write_summary(path: &Path, phases: &[PhaseSummary]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "phase",
            "opt_reward",
            "final_mean",
            "final_lo",
            "final_hi",
            "final_ratio",
            "average_mean",
            "average_lo",
            "average_hi",
            "iterations_to_95_mean",
            "never_reached_95",
            "seeds",
            "best_final_mean",
            "best_final_ratio",
            "ceiling_ratio",
            "near_opt_seeds",
            "climb_seeds",
            "climb_share",
        ])?;
        for s in phases {
            let mut rec = vec![s.phase.to_string()];
            rec.extend(
                [
                    s.opt_reward,
                    s.final_mean,
                    s.final_lo,
                    s.final_hi,
                    s.final_ratio,
                    s.average_mean,
                    s.average_lo,
                    s.average_hi,
                    s.iterations_to_95_mean,
                ]
                .iter()
                .map(|x| fmt_opt(*x)),
            );
            rec.push(s.never_reached_95.to_string());
            rec.push(s.seeds.to_string());
            rec.extend(
                [s.best_final_mean, s.best_final_ratio, s.ceiling_ratio]
                    .iter()
                    .map(|x| fmt_opt(*x)),
            );
            rec.push(s.near_opt_seeds.to_string());
            rec.push(s.climb_seeds.to_string());
            rec.push(fmt_opt(s.climb_share));
            c.write_record(rec)?;
        }
        c.flush()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::curves::CurveRow;
    use crate::agents::methods::Method;
    use crate::agents::train::{tests::setup, train};

    #[test]
    fn train_writes_curves_and_summaries_that_agree() {
        let (s, tables) = setup();
        let dir = tempfile::tempdir().unwrap();
        let training = train(&s, &tables, &[Method::Irl, Method::HillClimb], 3).unwrap();
        let files = write_training(dir.path(), &training).unwrap();
        let report = &training.report;
        assert_eq!(report.methods.len(), 2);
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "irl-curves.csv",
                "irl-summary.csv",
                "hill-climb-curves.csv",
                "hill-climb-summary.csv",
                "train-report.json"
            ]
        );
        for (mr, runs) in report.methods.iter().zip(&training.runs) {
            assert_eq!(mr.method, runs.method);
            let mut rd =
                csv::Reader::from_path(dir.path().join(format!("{}-curves.csv", mr.method)))
                    .unwrap();
            let hdr: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
            assert_eq!(hdr[3], "reward");
            assert_eq!(hdr[8], "placement");
            assert_eq!(hdr[9], "best_reward");
            let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
            assert_eq!(rows.len(), 3 * 80);
            // The file is the runs held in memory, row for row.
            let held: Vec<&CurveRow> = runs.seeds.iter().flat_map(|r| &r.rows).collect();
            assert_eq!(held.len(), rows.len());
            for (h, r) in held.iter().zip(&rows) {
                assert_eq!(r[0].parse::<usize>().unwrap(), h.seed);
                assert_eq!(r[3].parse::<f64>().unwrap(), h.record.obs.reward);
                assert_eq!(r[8].parse::<usize>().unwrap(), h.record.obs.index);
            }
            for (ph, last_it) in [(0usize, 59usize), (1, 19)] {
                // Final reward and first 95 % crossing recomputed from the file.
                let opt = tables[ph].meta.opt.reward;
                let finals: Vec<f64> = rows
                    .iter()
                    .filter(|r| r[1] == *ph.to_string() && r[2] == *last_it.to_string())
                    .map(|r| r[3].parse().unwrap())
                    .collect();
                let sum = &mr.phases[ph];
                assert!((sum.final_mean - finals.iter().sum::<f64>() / 3.0).abs() < 1e-12);
                assert!((sum.final_ratio - sum.final_mean / opt).abs() < 1e-12);
                let mut never = 0;
                for seed in 0..3 {
                    let hit = rows
                        .iter()
                        .filter(|r| r[0] == *seed.to_string() && r[1] == *ph.to_string())
                        .position(|r| r[3].parse::<f64>().unwrap() >= 0.95 * opt);
                    never += hit.is_none() as usize;
                }
                assert_eq!(sum.never_reached_95, never);
            }
            let eps_blank = rows.iter().all(|r| r[7].is_empty());
            assert_eq!(eps_blank, mr.method == Method::HillClimb);
            let summary =
                std::fs::read_to_string(dir.path().join(format!("{}-summary.csv", mr.method)))
                    .unwrap();
            assert_eq!(summary.lines().count(), 3);
        }
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("train-report.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["methods"][0]["method"], "irl");
        assert_eq!(json["methods"][1]["method"], "hill-climb");
    }
}
