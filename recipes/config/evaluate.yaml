# The paper's test protocol (Table II). Override anything, e.g.
#   python recipes/evaluate.py world=envs/worlds/test.yaml 'policies=[random,oracle,runs/table1_2/checkpoint.pt]'
#   python recipes/evaluate.py suite=unseen 'policies=[pretrained/cleannav.pt,bump_turn,random]' max_steps=10000
world: test                           # a shipped world name or the path of any world file
suite: null                           # unseen (the rooms below and the test world), apartments (the homes below)
                                      #   or a folder of world files:
                                      #   the protocol in every room, beside the oracle, and summary.json (run
                                      #   again into the same out, a stopped suite resumes: finished rooms are read back)
unseen: {rooms: 20, first_seed: 1000000, with_test: true}   # training rooms' seeds are below 1,000,000
apartments: {rooms: 20, first_seed: 2000000}   # homes of 2-4 rooms with doorways; training apartments' seeds are
                                               #   below 1,000,000
policies: [random, bump_turn, oracle] # names (random, bump_turn, dirt_seeker, oracle) or paths of trained D3QNI2
                                      #   checkpoints (.pt), each optionally with its own settings in place of the
                                      #   lists below: 'dirt_seeker reflex=explore', 'x.pt eps=0.05 perception=ground_truth'
scripted_eyes: pretrained/generalist.pt   # whose FCRNO2 the scripted policies see with where they need a camera
                                      #   (dirt_seeker; random with a reflex): a policy file or an FCRNO2 checkpoint
runs: 3
max_steps: 100000                     # a run still short of all dirt here "did not finish"
seed: 0
stuck_steps: 300                      # a run ends as "stuck" after this many steps within stuck_distance m of one
stuck_distance: 1.0                   #   point (their mean) with no dirt visited (0: never); 1 m also catches a
                                      #   robot circling on the spot (up to 2 m across; its fastest, hardest turn: 1.5 m)
contact: stop                         # where a step that touches a wall or an obstacle leaves the robot: stop (its
                                      #   last free position) or slide (up to the contact, then along the surface)
epsilons: [0.0]                       # trained robots run once per rate: 0 greedy, e.g. [0.0, 0.05] side by side
reflexes: [none]                      # trained robots, dirt_seeker and random run once per scripted reflex:
                                      #   none; turn (on a bumper press, turn a random 45-180 degrees as bump_turn
                                      #   does); walk (turn, and after 150 steps without dirt, 100 steps of
                                      #   bump_turn's straight walk); shield (those, and a turn away from what its own
                                      #   depth shows within 0.75 m ahead); explore (a map of its own from its depth,
                                      #   dirt and odometry: on a press a turn towards the way out; when no dirt shows,
                                      #   the shortest path to a spot it saw or floor it has not looked at; a guard on
                                      #   that map over every action), e.g. [none, turn, walk]
perceptions: [own]                    # trained robots and dirt_seeker once per perception: own (the one it was
                                      #   trained with, or the scripted eyes'); ground_truth (the simulator's depth and
                                      #   dirt in its place: the upper bound that better perception could reach),
                                      #   e.g. [own, ground_truth]
progress_bars: true                   # a bar over each run's steps (over the runs with workers > 1)
workers: 1                            # processes running whole runs side by side (each run the same as alone;
                                      #   threads shared out among them)
lockstep: 1                           # runs of a row stepped together in one process, their FCRNO2 and Q-network
                                      #   one batch a step (0: all of a row's runs); 1: each run alone
out: outputs/evaluate
logger: {backend: none, mode: offline, project: cleannav, name: evaluate}   # wandb or csv to log it too

defaults:
  - evaluate_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
