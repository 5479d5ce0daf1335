//! The experience replay buffer: a ring of f32 allocated once.

use std::io::{Read, Write};

use rand::{Rng, RngExt};
use rl_core::persist::{read_f32s_into, read_u64, write_f32s, write_u64};
use rl_core::{PersistError, Transition};

use crate::error::{DdpgError, format_err};
use crate::explore::check_vec;

/// A ring buffer of transitions (s, a, r, s', terminated). Room for the full capacity is reserved
/// when the buffer is built, fallibly ([`DdpgError::OutOfMemory`] instead of an abort), and filled
/// in place: filling the ring never reallocates, and the OS commits the pages as they fill (so the
/// memory a run is checked against is the full capacity's, `crate::memory::replay_bytes`).
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    state_dim: usize,
    action_dim: usize,
    len: usize,
    next: usize,
    states: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_states: Vec<f32>,
    terminated: Vec<f32>,
}

/// A sampled mini-batch, laid out features × batch (column b = sample b). Preallocated.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    size: usize,
    /// States (state_dim × size).
    pub states: Vec<f32>,
    /// Actions (action_dim × size).
    pub actions: Vec<f32>,
    /// Rewards (size).
    pub rewards: Vec<f32>,
    /// Next states (state_dim × size).
    pub next_states: Vec<f32>,
    /// 1.0 where the transition terminated, else 0.0 (size).
    pub terminated: Vec<f32>,
    /// Buffer indices sampled (size).
    pub indices: Vec<usize>,
}

impl Batch {
    /// A batch of `size` samples of the given dimensions.
    pub fn new(size: usize, state_dim: usize, action_dim: usize) -> Self {
        Self {
            size,
            states: vec![0.0; size * state_dim],
            actions: vec![0.0; size * action_dim],
            rewards: vec![0.0; size],
            next_states: vec![0.0; size * state_dim],
            terminated: vec![0.0; size],
            indices: vec![0; size],
        }
    }

    /// Samples in the batch.
    pub fn size(&self) -> usize {
        self.size
    }
}

impl ReplayBuffer {
    /// An empty buffer, with room reserved for `capacity` transitions.
    ///
    /// # Errors
    /// [`DdpgError::ZeroDim`] for a capacity or dimension of 0; [`DdpgError::OutOfMemory`] when the
    /// room cannot be reserved.
    pub fn new(capacity: usize, state_dim: usize, action_dim: usize) -> Result<Self, DdpgError> {
        for (what, v) in [("replay capacity", capacity), ("state_dim", state_dim), ("action_dim", action_dim)]
        {
            if v == 0 {
                return Err(DdpgError::ZeroDim { what });
            }
        }
        let mut b = Self {
            capacity,
            state_dim,
            action_dim,
            len: 0,
            next: 0,
            states: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            next_states: Vec::new(),
            terminated: Vec::new(),
        };
        b.reserve()?;
        Ok(b)
    }

    /// Every field with the values it stores per transition.
    fn fields_mut(&mut self) -> [(&mut Vec<f32>, usize); 5] {
        let (s, a) = (self.state_dim, self.action_dim);
        [
            (&mut self.states, s),
            (&mut self.actions, a),
            (&mut self.rewards, 1),
            (&mut self.next_states, s),
            (&mut self.terminated, 1),
        ]
    }

    /// Reserves room for the full capacity in every field (a no-op once reserved; a clone, which
    /// keeps only the filled part, reserves again at its first push).
    fn reserve(&mut self) -> Result<(), DdpgError> {
        let (c, s, a) = (self.capacity, self.state_dim, self.action_dim);
        let oom = |source| DdpgError::OutOfMemory {
            what: "replay buffer",
            bytes: crate::memory::replay_bytes(c, s, a),
            source,
        };
        for (v, per) in self.fields_mut() {
            // c × per cannot overflow where c × per f32 fit in memory: an overflow cannot fit.
            let total = c.saturating_mul(per);
            if v.capacity() < total {
                v.try_reserve_exact(total - v.len()).map_err(oom)?;
            }
        }
        Ok(())
    }

    /// Stores a transition, overwriting the oldest when full.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values (named by field and index); nothing is stored then.
    pub fn push(&mut self, t: &Transition<'_>) -> Result<(), DdpgError> {
        check_vec("state", t.state, self.state_dim)?;
        check_vec("action", t.action, self.action_dim)?;
        // Rewards are f64 up to here; the ring stores them as f32 like every other field.
        let reward = t.reward as f32;
        check_vec("reward", &[reward], 1)?;
        check_vec("next_state", t.next_state, self.state_dim)?;
        let (i, s, a) = (self.next, self.state_dim, self.action_dim);
        let terminated = if t.terminated { 1.0 } else { 0.0 };
        if self.len < self.capacity {
            // Filling: slot i = len is the end of every field, within the reserved room.
            debug_assert_eq!(i, self.len);
            self.reserve()?;
            self.states.extend_from_slice(t.state);
            self.actions.extend_from_slice(t.action);
            self.rewards.push(reward);
            self.next_states.extend_from_slice(t.next_state);
            self.terminated.push(terminated);
        } else {
            self.states[i * s..(i + 1) * s].copy_from_slice(t.state);
            self.actions[i * a..(i + 1) * a].copy_from_slice(t.action);
            self.rewards[i] = reward;
            self.next_states[i * s..(i + 1) * s].copy_from_slice(t.next_state);
            self.terminated[i] = terminated;
        }
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No transition stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Maximum transitions kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Slot the next push writes.
    pub fn next_slot(&self) -> usize {
        self.next
    }

    /// Reads back the transition in slot `i` (slots fill 0, 1, … and wrap at capacity).
    pub fn get(&self, i: usize) -> Option<Transition<'_>> {
        if i >= self.len {
            return None;
        }
        let (s, a) = (self.state_dim, self.action_dim);
        Some(Transition {
            state: &self.states[i * s..(i + 1) * s],
            action: &self.actions[i * a..(i + 1) * a],
            reward: f64::from(self.rewards[i]),
            next_state: &self.next_states[i * s..(i + 1) * s],
            terminated: self.terminated[i] != 0.0,
        })
    }

    /// Fills `batch` with `batch.size()` transitions drawn uniformly with replacement from `rng`
    /// (one `random_range(0..len)` per sample, in order).
    ///
    /// # Errors
    /// An empty buffer, or a batch of other dimensions.
    pub fn sample(&self, rng: &mut dyn Rng, batch: &mut Batch) -> Result<(), DdpgError> {
        if self.len == 0 {
            return Err(rl_core::LengthError { what: "replay buffer (sampling)", got: 0, expected: 1 }.into());
        }
        let (s, a) = (self.state_dim, self.action_dim);
        if batch.states.len() != batch.size * s || batch.actions.len() != batch.size * a {
            let expected = batch.size * s;
            return Err(
                rl_core::LengthError { what: "batch states", got: batch.states.len(), expected }.into()
            );
        }
        for b in 0..batch.size {
            let i = rng.random_range(0..self.len);
            batch.indices[b] = i;
            batch.states[b * s..(b + 1) * s].copy_from_slice(&self.states[i * s..(i + 1) * s]);
            batch.actions[b * a..(b + 1) * a].copy_from_slice(&self.actions[i * a..(i + 1) * a]);
            batch.rewards[b] = self.rewards[i];
            batch.next_states[b * s..(b + 1) * s].copy_from_slice(&self.next_states[i * s..(i + 1) * s]);
            batch.terminated[b] = self.terminated[i];
        }
        Ok(())
    }

    /// Writes the filled part of the buffer (raw f32, exact).
    pub(crate) fn save_state(&self, w: &mut dyn Write) -> Result<(), PersistError> {
        write_u64(w, self.capacity as u64)?;
        write_u64(w, self.len as u64)?;
        write_u64(w, self.next as u64)?;
        let (n, s, a) = (self.len, self.state_dim, self.action_dim);
        if n == 0 {
            return Ok(());
        }
        write_f32s(w, &self.states[..n * s])?;
        write_f32s(w, &self.actions[..n * a])?;
        write_f32s(w, &self.rewards[..n])?;
        write_f32s(w, &self.next_states[..n * s])?;
        write_f32s(w, &self.terminated[..n])?;
        Ok(())
    }

    /// Restores a buffer written by `save_state` for the same capacity and dimensions.
    pub(crate) fn load_state(&mut self, r: &mut dyn Read) -> Result<(), PersistError> {
        let cap = read_u64(r)?;
        if cap != self.capacity as u64 {
            return Err(format_err("replay buffer", format!("capacity {cap}, expected {}", self.capacity)));
        }
        let len = read_u64(r)?;
        let next = read_u64(r)?;
        if len > cap || next >= cap || (len < cap && next != len) {
            return Err(format_err("replay buffer", format!("len {len}, next {next} with capacity {cap}")));
        }
        let (n, s, a) = (len as usize, self.state_dim, self.action_dim);
        self.reserve().map_err(|e| format_err("replay buffer", e.to_string()))?;
        for (v, per) in self.fields_mut() {
            v.clear();
            v.resize(n * per, 0.0);
        }
        self.len = n;
        self.next = next as usize;
        if n == 0 {
            return Ok(());
        }
        read_f32s_into(r, &mut self.states[..n * s], "replay states")?;
        read_f32s_into(r, &mut self.actions[..n * a], "replay actions")?;
        read_f32s_into(r, &mut self.rewards[..n], "replay rewards")?;
        read_f32s_into(r, &mut self.next_states[..n * s], "replay next_states")?;
        read_f32s_into(r, &mut self.terminated[..n], "replay terminated")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::rng::stream;

    fn t<'a>(s: &'a [f32], a: &'a [f32], r: f32, s2: &'a [f32], term: bool) -> Transition<'a> {
        Transition { state: s, action: a, reward: f64::from(r), next_state: s2, terminated: term }
    }

    #[test]
    fn wraps_around_overwriting_the_oldest() {
        let mut b = ReplayBuffer::new(3, 1, 1).unwrap();
        for k in 0..5 {
            let x = k as f32;
            b.push(&t(&[x], &[-x / 10.0], x * 2.0, &[x + 1.0], k == 4)).unwrap();
        }
        // Pushes 0..5 into 3 slots: slot 0 ← 3, slot 1 ← 4, slot 2 ← 2.
        assert_eq!(b.len(), 3);
        assert_eq!(b.next_slot(), 2);
        assert_eq!(b.get(0).unwrap(), t(&[3.0], &[-0.3], 6.0, &[4.0], false));
        assert_eq!(b.get(1).unwrap().state, &[4.0]);
        assert!(b.get(1).unwrap().terminated);
        assert_eq!(b.get(2).unwrap().state, &[2.0]);
        assert!(b.get(3).is_none());
    }

    #[test]
    fn rejects_bad_transitions() {
        let mut b = ReplayBuffer::new(3, 2, 1).unwrap();
        let e = b.push(&t(&[0.0], &[0.0], 0.0, &[0.0, 0.0], false)).unwrap_err();
        assert!(matches!(e, DdpgError::Length(rl_core::LengthError { what: "state", got: 1, expected: 2 })));
        let e = b.push(&t(&[0.0, 0.0], &[f32::NAN], 0.0, &[0.0, 0.0], false)).unwrap_err();
        assert!(matches!(e, DdpgError::NonFinite(rl_core::NonFiniteError { what: "action", index: 0, .. })));
        let e = b.push(&t(&[0.0, 0.0], &[0.0], f32::INFINITY, &[0.0, 0.0], false)).unwrap_err();
        assert!(matches!(e, DdpgError::NonFinite(rl_core::NonFiniteError { what: "reward", .. })));
        let e = b.push(&t(&[0.0, 0.0], &[0.0], 0.0, &[0.0, f32::NAN], false)).unwrap_err();
        assert!(matches!(
            e,
            DdpgError::NonFinite(rl_core::NonFiniteError { what: "next_state", index: 1, .. })
        ));
        assert!(b.is_empty());
        assert!(matches!(ReplayBuffer::new(0, 1, 1), Err(DdpgError::ZeroDim { .. })));
    }

    #[test]
    fn samples_uniformly_and_copies_rows() {
        let mut b = ReplayBuffer::new(4, 2, 1).unwrap();
        for k in 0..4 {
            let x = k as f32;
            b.push(&t(&[x, -x], &[x], x, &[x + 0.5, 0.0], false)).unwrap();
        }
        let mut batch = Batch::new(4000, 2, 1);
        b.sample(&mut stream(3, "replay"), &mut batch).unwrap();
        let mut counts = [0usize; 4];
        for (j, &i) in batch.indices.iter().enumerate() {
            counts[i] += 1;
            assert_eq!(batch.states[2 * j], i as f32);
            assert_eq!(batch.states[2 * j + 1], -(i as f32));
            assert_eq!(batch.next_states[2 * j], i as f32 + 0.5);
            assert_eq!(batch.rewards[j], i as f32);
        }
        // Each count ~ Binomial(4000, 1/4): mean 1000, sd 27.4; 5 sd.
        assert!(counts.iter().all(|&c| (863..=1137).contains(&c)), "{counts:?}");
    }

    #[test]
    fn a_capacity_that_cannot_be_reserved_is_an_error_not_an_abort() {
        // More bytes than an address space holds (and than any allocator grants): refused up front.
        for (capacity, s) in [(usize::MAX / 2, 4), (1 << 60, 1)] {
            let e = ReplayBuffer::new(capacity, s, 1).unwrap_err();
            assert!(matches!(e, DdpgError::OutOfMemory { what: "replay buffer", .. }), "{e}");
            assert!(e.to_string().starts_with("replay buffer: cannot reserve "), "{e}");
        }
    }

    #[test]
    fn filling_never_reallocates_and_a_clone_reserves_again() {
        let mut b = ReplayBuffer::new(5, 2, 1).unwrap();
        let ptr = b.states.as_ptr();
        assert!(b.states.capacity() >= 10 && b.rewards.capacity() >= 5);
        for k in 0..7 {
            let x = k as f32;
            b.push(&t(&[x, x], &[x], x, &[x, x], false)).unwrap();
        }
        assert_eq!((b.states.as_ptr(), b.states.len(), b.len()), (ptr, 10, 5));
        // A clone keeps only the filled part: one of a part-filled buffer reserves at its next push.
        let mut part = ReplayBuffer::new(5, 2, 1).unwrap();
        part.push(&t(&[1.0, 1.0], &[1.0], 1.0, &[1.0, 1.0], true)).unwrap();
        let mut c = part.clone();
        c.push(&t(&[2.0, 2.0], &[2.0], 2.0, &[2.0, 2.0], false)).unwrap();
        assert!(c.states.capacity() >= 10 && c.terminated.capacity() >= 5);
        assert_eq!((c.get(0).unwrap().state, c.get(1).unwrap().state), (&[1.0, 1.0][..], &[2.0, 2.0][..]));
    }

    #[test]
    fn state_round_trips() {
        let mut b = ReplayBuffer::new(3, 1, 1).unwrap();
        for k in 0..4 {
            b.push(&t(&[k as f32], &[0.5], 1.0, &[0.0], k % 2 == 0)).unwrap();
        }
        let mut bytes = Vec::new();
        b.save_state(&mut bytes).unwrap();
        let mut c = ReplayBuffer::new(3, 1, 1).unwrap();
        c.load_state(&mut bytes.as_slice()).unwrap();
        assert_eq!(b, c);
        let mut d = ReplayBuffer::new(4, 1, 1).unwrap();
        assert!(d.load_state(&mut bytes.as_slice()).is_err());
    }
}
