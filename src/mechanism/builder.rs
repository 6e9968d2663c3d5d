//! Assembling a machine description: links and tree joints put in tree order (the root first,
//! every joint after its parent's), the closures checked at the home pose. The URDF loader
//! and [`MechanismBuilder`] (a machine made in code) both go through here.

use std::collections::VecDeque;

use nalgebra::Point3;

use super::{ClosureDesc, JointDesc, LinkDesc, Mechanism, MechanismError, ProbeSpec};

/// Put `links` and `joints` in tree order: exactly one root (a link no joint has as its
/// child), moved to index 0; every link reachable from it (no cycle, nothing detached); the
/// joints ordered breadth first from the root, their link indices renumbered. Returns the
/// ordered joints and, per old link index, the new one. `source` names the description in
/// messages.
pub(crate) fn tree_order(
    links: &mut [LinkDesc],
    joints: &[JointDesc],
    source: &str,
) -> Result<(Vec<JointDesc>, Vec<usize>), MechanismError> {
    let err = |message: String| MechanismError::Inconsistent {
        file: source.to_string(),
        message,
    };
    let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
    for j in joints {
        if parent_of[j.child].replace(j.parent).is_some() {
            return Err(err(format!(
                "link `{}` has two parent joints (a tree has one; loops are closures)",
                links[j.child].name
            )));
        }
    }
    // Exactly one root; every link reachable from it (no cycle, nothing detached).
    let roots: Vec<usize> = (0..links.len()).filter(|&i| parent_of[i].is_none()).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots.iter().map(|&i| links[i].name.as_str()).collect();
        return Err(err(format!(
            "expected exactly one root link, found {} ({}): a cycle or a detached link",
            roots.len(),
            names.join(", ")
        )));
    }
    let root = roots[0];
    let mut order = Vec::new();
    let mut seen = vec![false; links.len()];
    seen[root] = true;
    let mut queue = VecDeque::from([root]);
    while let Some(l) = queue.pop_front() {
        for (ji, j) in joints.iter().enumerate() {
            if j.parent == l && !seen[j.child] {
                seen[j.child] = true;
                order.push(ji);
                queue.push_back(j.child);
            }
        }
    }
    if let Some(l) = seen.iter().position(|s| !s) {
        return Err(err(format!(
            "link `{}` is on a cycle of joints, not reachable from the root `{}`",
            links[l].name, links[root].name
        )));
    }
    // Re-index: root first.
    links.swap(0, root);
    let new_index: Vec<usize> = (0..links.len())
        .map(|i| match i {
            0 => root,
            i if i == root => 0,
            i => i,
        })
        .collect();
    let mut ordered: Vec<JointDesc> = order.iter().map(|&ji| joints[ji].clone()).collect();
    for j in &mut ordered {
        j.parent = new_index[j.parent];
        j.child = new_index[j.child];
        if let Some(d) = &mut j.drive {
            d.carriage = new_index[d.carriage];
        }
    }
    Ok((ordered, new_index))
}

impl Mechanism {
    /// Every closure's two points must coincide at the home pose (≤ 1 nm), or the physics
    /// world would start torn.
    pub fn check_closures(&self) -> Result<(), MechanismError> {
        let pose = self.home_poses();
        for c in &self.closures {
            let a = pose[c.parent] * Point3::from(c.parent_anchor);
            let b = pose[c.child] * Point3::from(c.child_anchor);
            let d = (a - b).norm();
            if d > 1e-9 {
                return Err(self.err_at(
                    c.line,
                    format!("pcmm:loop_closure {}", c.name),
                    format!(
                        "loop closure `{}`: its frames do not coincide at the home pose ({:.3} µm apart; expected ≤ 1 nm)",
                        c.name,
                        d * 1e6
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A machine made in code: add links (each call returns the link's index), then the joints,
/// closures and probe between them by those indices, and [`build`](Self::build) it.
#[derive(Debug, Clone)]
pub struct MechanismBuilder {
    name: String,
    source: String,
    links: Vec<LinkDesc>,
    joints: Vec<JointDesc>,
    closures: Vec<ClosureDesc>,
    probe: Option<ProbeSpec>,
}

impl MechanismBuilder {
    /// An empty machine called `name`; `source` names it in messages (e.g. `standard pcmm`).
    #[must_use]
    pub fn new(name: &str, source: &str) -> Self {
        Self {
            name: name.to_string(),
            source: source.to_string(),
            links: Vec::new(),
            joints: Vec::new(),
            closures: Vec::new(),
            probe: None,
        }
    }

    /// Add `link`; returns its index for the joints, closures and probe.
    pub fn link(&mut self, link: LinkDesc) -> usize {
        self.links.push(link);
        self.links.len() - 1
    }

    /// Add the tree joint `joint` (its `parent`, `child` and drive carriage are indices
    /// returned by [`link`](Self::link)).
    pub fn joint(&mut self, joint: JointDesc) {
        self.joints.push(joint);
    }

    /// Add the loop closure `closure`.
    pub fn closure(&mut self, closure: ClosureDesc) {
        self.closures.push(closure);
    }

    /// Set the touch-trigger probe.
    pub fn probe(&mut self, probe: ProbeSpec) {
        self.probe = Some(probe);
    }

    /// The machine: links and joints in tree order (the root link moved to index 0, the
    /// indices of the closures and the probe renumbered with it), the closures checked at the
    /// home pose. An index that names no link is an error.
    pub fn build(self) -> Result<Mechanism, MechanismError> {
        let Self {
            name,
            source,
            mut links,
            joints,
            mut closures,
            mut probe,
        } = self;
        let n = links.len();
        let bad = |what: String| MechanismError::Inconsistent {
            file: source.clone(),
            message: format!("{what}: no such link (the machine has {n})"),
        };
        for j in &joints {
            for (role, l) in [("parent", j.parent), ("child", j.child)]
                .into_iter()
                .chain(j.drive.as_ref().map(|d| ("drive carriage", d.carriage)))
            {
                if l >= n {
                    return Err(bad(format!("joint `{}`: {role} link {l}", j.name)));
                }
            }
        }
        for c in &closures {
            if c.parent.max(c.child) >= n {
                return Err(bad(format!(
                    "loop closure `{}`: link {}",
                    c.name,
                    c.parent.max(c.child)
                )));
            }
        }
        if let Some(p) = &probe
            && p.ball >= n
        {
            return Err(bad(format!("probe: ball link {}", p.ball)));
        }
        let (joints, new_index) = tree_order(&mut links, &joints, &source)?;
        for c in &mut closures {
            c.parent = new_index[c.parent];
            c.child = new_index[c.child];
        }
        if let Some(p) = &mut probe {
            p.ball = new_index[p.ball];
        }
        let m = Mechanism {
            name,
            links,
            joints,
            closures,
            probe,
            source,
        };
        m.check_closures()?;
        Ok(m)
    }
}
