//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan, 2002), for minimisation with
//! constraints: fast non-dominated sort, crowding distance, binary tournament, SBX
//! crossover and polynomial mutation with bounds, and Deb's constrained domination
//! (a feasible point beats an infeasible one; of two infeasible ones the smaller
//! violation wins).
//!
//! Every random number comes from one seeded [`Rng`] on the calling thread, and the
//! evaluations of a generation are handed over as one batch (which the caller may
//! run in parallel), so a seed fixes the whole search whatever the thread count.

use crate::rng::Rng;

/// Settings of a search.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Population size (rounded up to even).
    pub population: usize,
    /// Generations, the random start included (population x generations evaluations).
    pub generations: usize,
    /// Seed.
    pub seed: u64,
    /// SBX crossover probability per pair.
    pub crossover_probability: f64,
    /// SBX distribution index.
    pub crossover_eta: f64,
    /// Mutation probability per variable (None: 1 / variables).
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index.
    pub mutation_eta: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            population: 100,
            generations: 100,
            seed: 0,
            crossover_probability: 0.9,
            crossover_eta: 15.0,
            mutation_probability: None,
            mutation_eta: 20.0,
        }
    }
}

/// What an evaluation returns: the objectives (minimised) and the total constraint
/// violation (0 when feasible). A failed evaluation is `Evaluation::failed()`.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Objective values, minimised.
    pub objectives: Vec<f64>,
    /// Total constraint violation, >= 0; 0 is feasible.
    pub violation: f64,
}

impl Evaluation {
    /// A failed evaluation: infeasible, worse than any that ran.
    pub fn failed(objectives: usize) -> Evaluation {
        Evaluation { objectives: vec![f64::INFINITY; objectives], violation: f64::INFINITY }
    }
    /// Whether it satisfies every constraint.
    pub fn feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// One member of a population.
#[derive(Clone, Debug)]
pub struct Individual {
    /// Its evaluation number (0-based, in evaluation order).
    pub id: usize,
    /// The generation it was made in (0: the random start).
    pub generation: usize,
    /// Decision variables.
    pub x: Vec<f64>,
    /// Its evaluation.
    pub eval: Evaluation,
    /// Non-domination rank (0: the first front).
    pub rank: usize,
    /// Crowding distance within its front.
    pub crowding: f64,
}

/// The end of a search.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final population, best front first.
    pub population: Vec<Individual>,
    /// Every individual evaluated, in evaluation order.
    pub evaluated: Vec<Individual>,
}

/// Whether `a` constrained-dominates `b`.
pub fn dominates(a: &Evaluation, b: &Evaluation) -> bool {
    match (a.feasible(), b.feasible()) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => {
            let mut better = false;
            for (x, y) in a.objectives.iter().zip(&b.objectives) {
                if x > y {
                    return false;
                }
                if x < y {
                    better = true;
                }
            }
            better
        }
    }
}

/// Fast non-dominated sort: the fronts, as indices into `evals`, best first.
pub fn fronts(evals: &[&Evaluation]) -> Vec<Vec<usize>> {
    let n = evals.len();
    let mut dominated: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    let mut first = Vec::new();
    for p in 0..n {
        for q in 0..n {
            if p == q {
                continue;
            }
            if dominates(evals[p], evals[q]) {
                dominated[p].push(q);
            } else if dominates(evals[q], evals[p]) {
                count[p] += 1;
            }
        }
        if count[p] == 0 {
            first.push(p);
        }
    }
    let mut out = Vec::new();
    let mut current = first;
    while !current.is_empty() {
        let mut next = Vec::new();
        for &p in &current {
            for &q in &dominated[p] {
                count[q] -= 1;
                if count[q] == 0 {
                    next.push(q);
                }
            }
        }
        next.sort_unstable();
        out.push(current);
        current = next;
    }
    out
}

/// Crowding distances of one front (indices into `evals`), in the front's order.
pub fn crowding(evals: &[&Evaluation], front: &[usize]) -> Vec<f64> {
    let n = front.len();
    let mut d = vec![0.0; n];
    if n == 0 {
        return d;
    }
    let m = evals[front[0]].objectives.len();
    for k in 0..m {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| evals[front[a]].objectives[k].total_cmp(&evals[front[b]].objectives[k]));
        let lo = evals[front[order[0]]].objectives[k];
        let hi = evals[front[order[n - 1]]].objectives[k];
        d[order[0]] = f64::INFINITY;
        d[order[n - 1]] = f64::INFINITY;
        let range = hi - lo;
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        for w in 1..n.saturating_sub(1) {
            let gap = evals[front[order[w + 1]]].objectives[k] - evals[front[order[w - 1]]].objectives[k];
            d[order[w]] += gap / range;
        }
    }
    d
}

/// Ranks and crowding of a population, in place.
fn assign(pop: &mut [Individual]) {
    let evals: Vec<&Evaluation> = pop.iter().map(|i| &i.eval).collect();
    let fs = fronts(&evals);
    let mut rank = vec![0; pop.len()];
    let mut crowd = vec![0.0; pop.len()];
    for (r, f) in fs.iter().enumerate() {
        let c = crowding(&evals, f);
        for (&i, ci) in f.iter().zip(c) {
            rank[i] = r;
            crowd[i] = ci;
        }
    }
    for (i, ind) in pop.iter_mut().enumerate() {
        ind.rank = rank[i];
        ind.crowding = crowd[i];
    }
}

/// Binary tournament: lower rank wins, then larger crowding, then a coin.
fn tournament<'a>(pop: &'a [Individual], rng: &mut Rng) -> &'a Individual {
    let a = &pop[rng.below(pop.len())];
    let b = &pop[rng.below(pop.len())];
    if a.rank != b.rank {
        return if a.rank < b.rank { a } else { b };
    }
    if a.crowding != b.crowding {
        return if a.crowding > b.crowding { a } else { b };
    }
    if rng.uniform() < 0.5 {
        a
    } else {
        b
    }
}

/// Simulated binary crossover with bounds (Deb and Agrawal 1995; the NSGA-II code's form).
pub fn sbx(p1: &[f64], p2: &[f64], bounds: &[(f64, f64)], eta: f64, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = p1.to_vec();
    let mut c2 = p2.to_vec();
    for i in 0..p1.len() {
        if rng.uniform() > 0.5 || (p1[i] - p2[i]).abs() <= 1e-14 {
            continue;
        }
        let (yl, yu) = bounds[i];
        let (y1, y2) = if p1[i] < p2[i] { (p1[i], p2[i]) } else { (p2[i], p1[i]) };
        let u = rng.uniform();
        let spread = |beta: f64| {
            let alpha = 2.0 - beta.powf(-(eta + 1.0));
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (eta + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
            }
        };
        let bq1 = spread(1.0 + 2.0 * (y1 - yl) / (y2 - y1));
        let bq2 = spread(1.0 + 2.0 * (yu - y2) / (y2 - y1));
        let a = (0.5 * ((y1 + y2) - bq1 * (y2 - y1))).clamp(yl, yu);
        let b = (0.5 * ((y1 + y2) + bq2 * (y2 - y1))).clamp(yl, yu);
        if rng.uniform() <= 0.5 {
            c1[i] = b;
            c2[i] = a;
        } else {
            c1[i] = a;
            c2[i] = b;
        }
    }
    (c1, c2)
}

/// Polynomial mutation with bounds (Deb and Goyal 1996; the NSGA-II code's form).
pub fn mutate(x: &mut [f64], bounds: &[(f64, f64)], probability: f64, eta: f64, rng: &mut Rng) {
    for i in 0..x.len() {
        if rng.uniform() >= probability {
            continue;
        }
        let (yl, yu) = bounds[i];
        let y = x[i];
        let (d1, d2) = ((y - yl) / (yu - yl), (yu - y) / (yu - yl));
        let r = rng.uniform();
        let pow = 1.0 / (eta + 1.0);
        let dq = if r < 0.5 {
            let v = 2.0 * r + (1.0 - 2.0 * r) * (1.0 - d1).powf(eta + 1.0);
            v.powf(pow) - 1.0
        } else {
            let v = 2.0 * (1.0 - r) + 2.0 * (r - 0.5) * (1.0 - d2).powf(eta + 1.0);
            1.0 - v.powf(pow)
        };
        x[i] = (y + dq * (yu - yl)).clamp(yl, yu);
    }
}

/// Runs NSGA-II. `evaluate(first_id, batch)` evaluates a batch of points whose
/// evaluation numbers are `first_id..first_id + batch.len()`, returning one
/// [`Evaluation`] per point in order.
pub fn run<E, F>(bounds: &[(f64, f64)], settings: &Settings, mut evaluate: F) -> Result<Outcome, E>
where
    F: FnMut(usize, &[Vec<f64>]) -> Result<Vec<Evaluation>, E>,
{
    let n = settings.population.max(2).div_ceil(2) * 2;
    let pm = settings.mutation_probability.unwrap_or(1.0 / bounds.len().max(1) as f64);
    let mut rng = Rng::new(settings.seed);
    let mut evaluated: Vec<Individual> = Vec::new();
    let start: Vec<Vec<f64>> =
        (0..n).map(|_| bounds.iter().map(|&(lo, hi)| rng.uniform_in(lo, hi)).collect()).collect();
    let mut make =
        |xs: Vec<Vec<f64>>, generation: usize, evaluated: &mut Vec<Individual>| -> Result<Vec<Individual>, E> {
            let first = evaluated.len();
            let evals = evaluate(first, &xs)?;
            assert_eq!(evals.len(), xs.len(), "one evaluation per point");
            let inds: Vec<Individual> = xs
                .into_iter()
                .zip(evals)
                .enumerate()
                .map(|(k, (x, eval))| Individual { id: first + k, generation, x, eval, rank: 0, crowding: 0.0 })
                .collect();
            evaluated.extend(inds.iter().cloned());
            Ok(inds)
        };
    let mut pop = make(start, 0, &mut evaluated)?;
    assign(&mut pop);
    for generation in 1..settings.generations.max(1) {
        let mut children = Vec::with_capacity(n);
        while children.len() < n {
            let a = tournament(&pop, &mut rng).x.clone();
            let b = tournament(&pop, &mut rng).x.clone();
            let (mut c1, mut c2) = if rng.uniform() < settings.crossover_probability {
                sbx(&a, &b, bounds, settings.crossover_eta, &mut rng)
            } else {
                (a, b)
            };
            mutate(&mut c1, bounds, pm, settings.mutation_eta, &mut rng);
            mutate(&mut c2, bounds, pm, settings.mutation_eta, &mut rng);
            children.push(c1);
            children.push(c2);
        }
        let offspring = make(children, generation, &mut evaluated)?;
        let mut all = pop;
        all.extend(offspring);
        pop = select(all, n);
    }
    pop.sort_by(|a, b| a.rank.cmp(&b.rank).then(b.crowding.total_cmp(&a.crowding)).then(a.id.cmp(&b.id)));
    Ok(Outcome { population: pop, evaluated })
}

/// Elitist selection of `n` from parents and offspring: whole fronts, then the last
/// front by crowding distance (ties by evaluation order).
fn select(all: Vec<Individual>, n: usize) -> Vec<Individual> {
    let evals: Vec<&Evaluation> = all.iter().map(|i| &i.eval).collect();
    let fs = fronts(&evals);
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    for f in fs {
        if chosen.len() + f.len() <= n {
            chosen.extend(f);
            if chosen.len() == n {
                break;
            }
        } else {
            let c = crowding(&evals, &f);
            let mut order: Vec<usize> = (0..f.len()).collect();
            order.sort_by(|&a, &b| c[b].total_cmp(&c[a]).then(all[f[a]].id.cmp(&all[f[b]].id)));
            for k in order.into_iter().take(n - chosen.len()) {
                chosen.push(f[k]);
            }
            break;
        }
    }
    let mut pop: Vec<Individual> = chosen.into_iter().map(|i| all[i].clone()).collect();
    assign(&mut pop);
    pop
}

/// The non-dominated feasible members of a set (indices), in order.
pub fn pareto_set(evals: &[&Evaluation]) -> Vec<usize> {
    (0..evals.len())
        .filter(|&i| evals[i].feasible() && !(0..evals.len()).any(|j| j != i && dominates(evals[j], evals[i])))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(f: &[f64], v: f64) -> Evaluation {
        Evaluation { objectives: f.to_vec(), violation: v }
    }

    #[test]
    fn constrained_domination() {
        assert!(dominates(&ev(&[1.0, 1.0], 0.0), &ev(&[2.0, 1.0], 0.0)));
        assert!(!dominates(&ev(&[1.0, 2.0], 0.0), &ev(&[2.0, 1.0], 0.0)));
        assert!(dominates(&ev(&[9.0, 9.0], 0.0), &ev(&[0.0, 0.0], 0.1)));
        assert!(dominates(&ev(&[9.0, 9.0], 0.1), &ev(&[0.0, 0.0], 0.2)));
        assert!(dominates(&ev(&[9.0, 9.0], 0.1), &Evaluation::failed(2)));
        assert!(!dominates(&Evaluation::failed(2), &Evaluation::failed(2)));
    }

    #[test]
    fn fronts_and_crowding() {
        let e = [
            ev(&[1.0, 4.0], 0.0),
            ev(&[2.0, 2.0], 0.0),
            ev(&[4.0, 1.0], 0.0),
            ev(&[3.0, 3.0], 0.0),
            ev(&[5.0, 5.0], 0.0),
        ];
        let r: Vec<&Evaluation> = e.iter().collect();
        assert_eq!(fronts(&r), vec![vec![0, 1, 2], vec![3], vec![4]]);
        let c = crowding(&r, &[0, 1, 2]);
        assert!(c[0].is_infinite() && c[2].is_infinite());
        assert!((c[1] - (3.0 / 3.0 + 3.0 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn operators_stay_in_bounds() {
        let mut rng = Rng::new(1);
        let b = vec![(0.0, 1.0); 5];
        for _ in 0..2000 {
            let p: Vec<f64> = (0..5).map(|_| rng.uniform()).collect();
            let q: Vec<f64> = (0..5).map(|_| rng.uniform()).collect();
            let (mut c1, c2) = sbx(&p, &q, &b, 15.0, &mut rng);
            mutate(&mut c1, &b, 0.5, 20.0, &mut rng);
            assert!(c1.iter().chain(&c2).all(|x| (0.0..=1.0).contains(x)));
        }
    }
}
