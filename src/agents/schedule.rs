//! The phase schedule of the paper's protocol (SPEC.md 10): phase 0 trains for
//! `train_iterations` iterations, each further phase validates for `validation_iterations`,
//! learning allowed throughout. `skyhaul train` runs its learners through it and the Python
//! environments step it (`paper_schedule`), from this one definition.

use crate::scenario::Scenario;

/// Iterations of phase `p` (SPEC.md 10: 1500 in phase 0, 500 in each validation phase).
pub fn phase_iterations(scenario: &Scenario, p: usize) -> usize {
    if p == 0 {
        scenario.agents.train_iterations
    } else {
        scenario.agents.validation_iterations
    }
}

/// The schedule `skyhaul train` runs its learners through: every phase of the scenario in
/// order, phase p for `phase_iterations(scenario, p)` iterations of `steps_per_iteration`
/// environment steps each, as (phase, steps) pairs.
pub fn paper_schedule(scenario: &Scenario) -> Vec<(usize, usize)> {
    let steps = scenario.agents.steps_per_iteration;
    (0..scenario.phases.count)
        .map(|p| (p, phase_iterations(scenario, p) * steps))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_schedule_is_1500_then_500_iterations_of_t_steps() {
        // SPEC.md 10 / paper Table II: 1500 training iterations, 500 per validation phase.
        let mut s = Scenario::paper();
        assert_eq!(
            paper_schedule(&s),
            vec![(0, 1500), (1, 500), (2, 500), (3, 500), (4, 500), (5, 500)]
                .into_iter()
                .map(|(p, n)| (p, n * s.agents.steps_per_iteration))
                .collect::<Vec<_>>()
        );
        s.agents.steps_per_iteration = 3;
        s.agents.train_iterations = 4;
        s.agents.validation_iterations = 2;
        s.phases.count = 3;
        assert_eq!(paper_schedule(&s), vec![(0, 12), (1, 6), (2, 6)]);
    }
}
