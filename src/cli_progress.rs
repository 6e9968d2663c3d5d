//! The binary's progress display for physics runs: an indicatif bar per run on a terminal
//! (touches done of the plan, elapsed, ETA), plain lines on stderr otherwise.

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::Instant;

use pcmm::source::TouchProgress;

/// One plan in progress.
struct Plan {
    done: usize,
    total: usize,
    started: Instant,
    bar: Option<indicatif::ProgressBar>,
}

/// Progress of the physics runs of `pcmm run` (the run and the attribution's runs).
pub struct RunProgress {
    multi: Option<indicatif::MultiProgress>,
    plans: Mutex<BTreeMap<String, Plan>>,
}

impl RunProgress {
    /// Bars when stderr is a terminal, plain lines otherwise.
    pub fn new() -> Self {
        use std::io::IsTerminal as _;
        Self {
            multi: std::io::stderr()
                .is_terminal()
                .then(indicatif::MultiProgress::new),
            plans: Mutex::new(BTreeMap::new()),
        }
    }

    fn plans(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Plan>> {
        self.plans
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl TouchProgress for RunProgress {
    fn plan_started(&self, label: &str, points: usize) {
        let bar = self.multi.as_ref().map(|m| {
            let b = m.add(indicatif::ProgressBar::new(points as u64));
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:20} {pos}/{len} touches, {elapsed} elapsed, ETA {eta} — {wide_msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message(label.to_string());
            b
        });
        if bar.is_none() {
            eprintln!("physics: {label}: {points} planned points");
        }
        self.plans().insert(
            label.to_string(),
            Plan {
                done: 0,
                total: points,
                started: Instant::now(),
                bar,
            },
        );
    }

    fn point_done(&self, label: &str) {
        let mut plans = self.plans();
        let Some(p) = plans.get_mut(label) else {
            return;
        };
        p.done += 1;
        if let Some(b) = &p.bar {
            b.inc(1);
        } else if p.done < p.total && p.done % (p.total / 4).max(1) == 0 {
            // Plain lines: at each quarter, with the time so far and what is left at that rate.
            let t = p.started.elapsed().as_secs_f64();
            eprintln!(
                "physics: {label}: {}/{} touches, {t:.1} s, about {:.0} s left",
                p.done,
                p.total,
                t / p.done as f64 * (p.total - p.done) as f64
            );
        }
    }

    fn plan_finished(&self, label: &str) {
        if let Some(p) = self.plans().remove(label) {
            match p.bar {
                Some(b) => b.finish_and_clear(),
                None => eprintln!(
                    "physics: {label}: {} points done in {:.1} s",
                    p.done,
                    p.started.elapsed().as_secs_f64()
                ),
            }
        }
    }
}
