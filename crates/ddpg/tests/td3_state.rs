//! TD3's state through its public API: determinism, resume (`Persist`), model files and the
//! refusal of non-finite losses.

#[path = "support/td3.rs"]
mod td3_support;
#[path = "support/toy.rs"]
mod toy;

use ddpg::{Ddpg, DdpgError, DdpgParams};
use rl_core::rng::stream;
use rl_core::{Agent, Persist};
use td3_support::*;
use toy::*;

#[test]
fn same_seed_gives_bit_identical_runs() {
    let fingerprint = |ag: &ddpg::Td3| (bits(ag.actor().params()), bits(ag.critic_target(2).params()));
    let len = run_twice(|| td3(small(), 3, 2, 9), fingerprint);
    assert!(len > 60 * 2 + 50 * 3 - 1);
}

#[test]
fn save_state_load_state_continues_bit_identically() {
    for noise in noises() {
        // Delay 3; updates start at step 10 (warm-up), so the checkpoint after 44 steps follows 35
        // updates: mid-cycle (35 % 3 = 2).
        let p = small().noise(noise).replay_capacity(30).policy_delay(3);
        let mid_cycle = |first: &ddpg::Td3| assert_eq!(first.updates() % 3, 2);
        let (whole, second, bytes) = resume(|seed| td3(p.clone(), 3, 2, seed), 44, 80, mid_cycle);
        for i in [1, 2] {
            assert_eq!(bits(second.critic(i).params()), bits(whole.critic(i).params()));
            assert_eq!(bits(second.critic_target(i).params()), bits(whole.critic_target(i).params()));
            assert_eq!(second.critic_adam(i), whole.critic_adam(i));
        }
        assert_eq!(bits(second.actor_target().params()), bits(whole.actor_target().params()));
        assert_eq!((second.updates(), second.actor_updates()), (whole.updates(), whole.actor_updates()));
        // Another shape, a truncated state and a DDPG state are refused.
        assert_refuses(&mut td3(p.clone().hidden(vec![16, 13]), 3, 2, 7), &bytes);
        let ddpg = Ddpg::new(DdpgParams::default().check().unwrap(), 3, 2, &mut stream(0, "i")).unwrap();
        let mut dbytes = Vec::new();
        ddpg.save_state(&mut dbytes).unwrap();
        let e = td3(p, 3, 2, 7).load_state(&mut dbytes.as_slice()).unwrap_err().to_string();
        assert!(e.contains("TD3STATE"), "{e}");
    }
}

#[test]
fn model_files_hold_the_actor_and_both_critics() {
    let mut ag = td3(small(), 3, 2, 3);
    let (dir, bytes) = trained_and_saved(&mut ag, "model");
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut names: Vec<String> = st.names().into_iter().map(String::from).collect();
    names.sort();
    let mut want = Vec::new();
    for net in ["actor", "critic1", "critic2"] {
        for l in 0..3 {
            want.push(format!("{net}.{l}.bias"));
            want.push(format!("{net}.{l}.weight"));
        }
    }
    want.sort();
    assert_eq!(names, want);
    assert_eq!(st.tensor("critic2.0.weight").unwrap().shape(), &[16, 5]);
    let w = st.tensor("critic2.1.weight").unwrap();
    assert_eq!(f32s(w.data()), torch_weights(ag.critic(2), 1), "row-major [out, in] in the file");
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(ddpg::METADATA_FILE)).unwrap()).unwrap();
    assert_eq!(meta["format_version"], 1);
    assert_eq!(meta["algorithm"], "td3");
    assert_eq!(meta["critic"]["sizes"], serde_json::json!([5, 16, 12, 1]));
    let mut fresh = td3(small(), 3, 2, 4);
    fresh.load(&dir).unwrap();
    assert_acts_alike(&mut fresh, &mut ag);
    for i in [1, 2] {
        assert_eq!(fresh.critic(i), ag.critic(i));
        assert_eq!(fresh.critic_target(i), ag.critic(i));
    }
    assert_eq!(fresh.actor_target(), ag.actor());
    // A DDPG agent of the same shape refuses a TD3 model, and the other way round.
    let mut d =
        Ddpg::new(DdpgParams::default().hidden(vec![16, 12]).check().unwrap(), 3, 2, &mut stream(0, "i"))
            .unwrap();
    let e = d.load_model(&dir).unwrap_err().to_string();
    assert!(e.contains("algorithm \"td3\""), "{e}");
    let ddir = tmpdir("ddpg-model");
    d.save_model(&ddir).unwrap();
    let e = fresh.load_model(&ddir).unwrap_err().to_string();
    assert!(e.contains("algorithm \"ddpg\""), "{e}");
    std::fs::remove_dir_all(&ddir).unwrap();
    let mut wide = td3(small().hidden(vec![16, 13]), 3, 2, 4);
    assert!(wide.load(&dir).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_finite_critic_loss_stops_the_update_and_changes_nothing() {
    let mut ag = td3(small().warmup_steps(0), 3, 2, 1);
    let mut state = vec![0.1; 3];
    run(&mut ag, &mut state, &mut (stream(1, "n"), stream(1, "r")), 8, &mut Vec::new());
    // Critic 2's weights ±1e30: its output overflows to ±inf, critic 1 stays finite.
    edit_model(&mut ag, "poison", |tensor, values| {
        let poisoned = tensor.starts_with("critic2") && tensor.ends_with("weight");
        if poisoned { values.into_iter().map(|w| w.signum() * 1e30).collect() } else { values }
    });
    let before = ag.clone();
    let e = ag.update_step(&mut stream(1, "r")).unwrap_err();
    // Critic 2's target value is not finite, so neither is the shared target y: critic 1's loss is
    // the first one checked. (Update 0 ran at step 8.)
    assert!(matches!(e, DdpgError::NonFiniteLoss { which: "q_loss", update: 1, .. }), "{e}");
    for i in [1, 2] {
        assert_eq!(bits(ag.critic(i).params()), bits(before.critic(i).params()));
        assert_eq!(ag.critic_adam(i), before.critic_adam(i));
    }
    assert_eq!(ag.updates(), 1);
}
