//! One trained network: the online parameters, their soft-updated target, Adam and the gradient.

use crate::adam::Adam;
use crate::error::DdpgError;
use crate::explore::check_net;
use crate::mlp::Mlp;
use crate::params::DdpgParams;

/// A network's names in errors, model files and checkpoints.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct NetNames {
    /// The online network ("actor", "critic", "critic1", …): tensor prefix and error name.
    pub(crate) net: &'static str,
    /// Its target network in checkpoint errors.
    pub(crate) target: &'static str,
    /// Its optimiser in checkpoint errors.
    pub(crate) adam: &'static str,
    /// The loss it is trained on, as reported in errors and [`rl_core::UpdateStats`].
    pub(crate) loss: &'static str,
}

/// The actor μ of both agents.
pub(crate) const ACTOR: NetNames =
    NetNames { net: "actor", target: "actor_target", adam: "actor adam", loss: "policy_loss" };
/// DDPG's critic Q.
pub(crate) const CRITIC: NetNames =
    NetNames { net: "critic", target: "critic_target", adam: "critic adam", loss: "q_loss" };
/// TD3's first critic Q1 (the one the actor is trained through).
pub(crate) const CRITIC1: NetNames =
    NetNames { net: "critic1", target: "critic1_target", adam: "critic1 adam", loss: "q_loss" };
/// TD3's second critic Q2.
pub(crate) const CRITIC2: NetNames =
    NetNames { net: "critic2", target: "critic2_target", adam: "critic2 adam", loss: "q2_loss" };

/// A network with its target (starting equal to it), its Adam and its gradient buffer.
#[derive(Clone, Debug)]
pub(crate) struct TrainedNet {
    pub(crate) names: &'static NetNames,
    pub(crate) net: Mlp,
    pub(crate) target: Mlp,
    pub(crate) adam: Adam,
    pub(crate) grad: Vec<f32>,
}

impl TrainedNet {
    /// `net` trained by Adam at learning rate `lr` with the β1, β2 and ε of `p`.
    pub(crate) fn new(names: &'static NetNames, net: Mlp, lr: f32, p: &DdpgParams) -> Self {
        let n = net.n_params();
        Self {
            names,
            adam: Adam::new(n, lr, p.adam_beta1, p.adam_beta2, p.adam_eps),
            grad: vec![0.0; n],
            target: net.clone(),
            net,
        }
    }

    /// Errors with the first non-finite value of the gradient, at update `update`.
    pub(crate) fn check_grad(&self, update: u64) -> Result<(), DdpgError> {
        check_net("gradient", self.names.net, &self.net, &self.grad, update)
    }

    /// An Adam step on the gradient, fused with the soft target update θ' ← τθ + (1 − τ)θ' when
    /// `tau` is given; errors with the first non-finite weight after it.
    pub(crate) fn step(&mut self, tau: Option<f32>, update: u64) -> Result<(), DdpgError> {
        let finite = match tau {
            Some(tau) => self.adam.step_and_soft_update(
                self.net.params_mut(),
                &self.grad,
                self.target.params_mut(),
                tau,
            ),
            None => self.adam.step(self.net.params_mut(), &self.grad),
        };
        if !finite {
            check_net("weight", self.names.net, &self.net, self.net.params(), update)?;
        }
        Ok(())
    }
}
