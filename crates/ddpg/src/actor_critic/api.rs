//! The public API both agents have in common, written once over their `core` field.

/// For `$agent` (a struct with `core: ActorCritic<C>` and the inherent `update_step`): the shared
/// inherent methods (networks, optimiser, replay, counters, acting, model files) and
/// `rl_core::Agent`. `$algorithm` is the `algorithm` of its model files, `$layout` their `layout`,
/// `$nets` names their networks in the docs.
macro_rules! actor_critic_api {
    ($agent:ty, algorithm: $algorithm:literal, layout: $layout:expr, nets: $nets:literal) => {
        impl $agent {
            /// The online actor μ.
            pub fn actor(&self) -> &$crate::Mlp {
                &self.core.actor.net
            }

            /// The target actor μ'.
            pub fn actor_target(&self) -> &$crate::Mlp {
                &self.core.actor.target
            }

            /// The actor's optimiser.
            pub fn actor_adam(&self) -> &$crate::Adam {
                &self.core.actor.adam
            }

            /// The replay buffer.
            pub fn replay(&self) -> &$crate::ReplayBuffer {
                &self.core.replay
            }

            /// Explore actions chosen so far (the first `warmup_steps` are uniform random).
            pub fn explore_steps(&self) -> u64 {
                self.core.explorer.explore_steps
            }

            /// Updates done so far (each trains every critic).
            pub fn updates(&self) -> u64 {
                self.core.updates
            }

            /// Action components that μ(s) + noise pushed outside [−1, 1] and that were clipped
            /// (docs/DESIGN.md §4).
            pub fn clipped_actions(&self) -> u64 {
                self.core.explorer.clipped_actions
            }

            /// [`rl_core::Agent::act`] into a caller's buffer (no allocation). Explore: uniform in
            /// [−1, 1] for the first `warmup_steps` Explore calls, then clip(μ(s) + noise, −1, 1);
            /// Greedy: μ(s).
            ///
            /// # Errors
            /// A state or `out` of the wrong length, or a non-finite state value.
            pub fn act_into(
                &mut self,
                state: &[$crate::Real],
                mode: rl_core::Mode,
                rng: &mut dyn rl_core::Rng,
                out: &mut [$crate::Real],
            ) -> Result<(), $crate::DdpgError> {
                let core = &mut self.core;
                core.explorer.act(&core.actor.net, core.params.warmup_steps, state, mode, rng, out)
            }

            /// The greedy actions μ(s) for a batch of states (state_dim × n, column-major) into
            /// `out` (action_dim × n). Allocates a workspace for `n`.
            ///
            /// # Errors
            /// Lengths that do not fit.
            pub fn policy_batch(
                &self,
                states: &[$crate::Real],
                out: &mut [$crate::Real],
            ) -> Result<(), $crate::DdpgError> {
                let (s, a) = (self.core.state_dim, self.core.action_dim);
                let n = states.len() / s;
                if states.len() != n * s || out.len() != n * a {
                    let (got, expected) = (out.len(), n * a);
                    return Err(rl_core::LengthError { what: "policy_batch out", got, expected }.into());
                }
                let actor = &self.core.actor.net;
                let mut ws = actor.workspace(n);
                ws.input_mut(n).copy_from_slice(states);
                actor.forward(&mut ws, n);
                out.copy_from_slice(ws.output(n));
                Ok(())
            }

            /// [`rl_core::Agent::observe`] with this crate's error.
            ///
            /// # Errors
            /// Wrong lengths or non-finite values.
            pub fn observe_transition(
                &mut self,
                t: &rl_core::Transition<'_>,
            ) -> Result<(), $crate::DdpgError> {
                self.core.replay.push(t)
            }

            #[doc = concat!("The metadata `save_model` writes (`algorithm` \"", $algorithm, "\").")]
            /// Its `critic` is the shape of each critic.
            pub fn model_metadata(&self) -> $crate::ModelMetadata {
                self.core.model_metadata($algorithm, $layout)
            }

            #[doc = concat!("Writes the online networks to `dir/model.safetensors` (tensors \
                `{net}.{i}.weight` `[out, in]` row-major as `torch.nn.Linear` stores them and \
                `{net}.{i}.bias` `[out]`, for net = ", $nets, ") and `dir/model.json` \
                ([`crate::ModelMetadata`]), each atomically, weights first.")]
            ///
            /// # Errors
            /// I/O failures.
            pub fn save_model(&self, dir: &std::path::Path) -> Result<(), $crate::DdpgError> {
                self.core.save_model(dir, &self.model_metadata())
            }

            #[doc = concat!("Loads a model written by [`", stringify!($agent), "::save_model`] into the \
                online and target networks (the targets are set equal to the loaded networks; \
                optimisers, replay and counters are kept).")]
            ///
            /// # Errors
            /// I/O failures, another format version or algorithm, or shapes that differ from this
            /// agent's.
            pub fn load_model(&mut self, dir: &std::path::Path) -> Result<(), $crate::DdpgError> {
                let mine = self.model_metadata();
                self.core.load_model(dir, &mine)
            }
        }

        impl rl_core::Agent for $agent {
            fn state_dim(&self) -> usize {
                self.core.state_dim
            }

            fn action_dim(&self) -> usize {
                self.core.action_dim
            }

            fn begin_episode(&mut self) {
                self.core.explorer.noise.reset();
            }

            fn act(
                &mut self,
                state: &[rl_core::Real],
                mode: rl_core::Mode,
                rng: &mut dyn rl_core::Rng,
            ) -> Result<Vec<rl_core::Real>, rl_core::AgentError> {
                let mut out = vec![0.0; self.core.action_dim];
                self.act_into(state, mode, rng, &mut out)?;
                Ok(out)
            }

            fn observe(&mut self, transition: rl_core::Transition<'_>) -> Result<(), rl_core::AgentError> {
                Ok(self.observe_transition(&transition)?)
            }

            fn update(
                &mut self,
                rng: &mut dyn rl_core::Rng,
            ) -> Result<Option<rl_core::UpdateStats>, rl_core::AgentError> {
                Ok(self.update_step(rng)?)
            }

            fn save(&self, dir: &std::path::Path) -> Result<(), rl_core::AgentError> {
                Ok(self.save_model(dir)?)
            }

            fn load(&mut self, dir: &std::path::Path) -> Result<(), rl_core::AgentError> {
                Ok(self.load_model(dir)?)
            }
        }
    };
}
pub(crate) use actor_critic_api;
