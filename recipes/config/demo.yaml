# `make demo`: the shipped generalist (pretrained/generalist.pt, greedy, with the scripted explore reflexes) in the
# test world by the paper's protocol, beside the learned navigator alone (pretrained/navigator.pt), dirt_seeker (the
# steer-at-dirt rule, with the same reflexes), random, bump_turn and the map-knowing oracle, then in 3 rooms of the
# unseen suite; writes outputs/demo/report.html and report.md (Table II, route maps, dirt visited over steps, the
# robot's training reward curve, a video). Show another robot:
#   python recipes/demo.py policy=pretrained/cleannav_2.pt 'evaluate.reflexes=[none]' 'evaluate.epsilons=[0.0,0.05]' out=outputs/demo_cleannav_2
defaults:
  - demo_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

policy: pretrained/generalist.pt          # a policy file (recipes/export.py) or a D3QNI2 training checkpoint
navigator: pretrained/navigator.pt        # shown alone in the test world (reflex=none: every action its network's);
                                          #   null: no row
out: outputs/demo
evaluate:                                  # recipes/config/evaluate.yaml
  world: test
  runs: 3
  max_steps: 10000                         # the unseen suite's cap (bump_turn needs about 5,600); the stuck rule ends a frozen run
  workers: 2                               # runs side by side, each as it runs alone
  contact: slide                           # the contact model the generalist trained under (every robot and baseline here)
  epsilons: [0.0]                          # greedy; [0.0, 0.05] adds a random action one step in 20 (the DQN
                                           #   evaluation convention), which breaks the loops a greedy robot can drive
  reflexes: [explore]                      # its own map beside the network and dirt_seeker (cleannav/navigation/;
                                           #   scripted, not learned); [none, explore] shows them alone too
video: {steps: 600, every: 2, fps: 10, scale: 2.0}   # the first run: RGB | depth | dirt | route from above
unseen: {rooms: 3, runs: 1, max_steps: 2000}       # the first rooms of the unseen suite (seeds 1,000,000 up; 0: none)

hydra:
  run:
    dir: .
  output_subdir: null
