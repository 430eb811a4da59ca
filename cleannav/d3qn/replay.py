"""A replay buffer that stores each perception frame once and re-stacks at sampling.

A transition of the stacked buffer holds both 4-frame stacks, now and next (8 frames a view); here a row
holds the newest frame of its observation and the stacks are rebuilt from the rows of the same worker's
earlier steps (written by hand: TorchRL's slice-sampling `CatFrames` replay transform still stores the
`next` frames, twice the 1 GB a full buffer may take). Rows are written time-major, one per worker a
step, so a worker's previous step is `workers` rows back. What no row holds is kept beside them: the
next frame of each worker's newest step (until its successor row is written) and the last frame of an
episode cut by the step cap (truncated: bootstrapped from it). A terminated transition's next stack is
never used (its target is the reward alone), so it repeats the newest frame.

Sampling is TorchRL's, prioritized or uniform, over rows; the few oldest rows whose earlier frames
were overwritten (at most 3 steps' worth, 3 x workers rows) are drawn again, which is the same
distribution over the rows that can be stacked.
"""

from __future__ import annotations

from pathlib import Path

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import TensorDictReplayBuffer

from modules.d3qn import FRAMES

DEMO_KEY = "demo"
"""A row's flag of a step the teacher labelled (`cleannav.d3qn.demonstrations`), kept when the batch has it."""
EXPERT_KEY = "expert_action"
"""A row's teacher action where `demo` is set (the action taken where it is not), kept when the batch has it."""
TAUGHT_KEY = "taught"
"""A step's flag: the teacher drove it (its episode's record says so); the replay does not keep it."""

FLAGS = ("done", "terminated", "truncated")
STATE_FILE = "frame_stacks.pt"


def by_worker(batch: TensorDictBase) -> TensorDictBase:
    """A collector batch as (workers, steps): one env's (steps,) batch gets a worker dim of 1."""
    return batch.unsqueeze(0) if batch.ndim == 1 else batch


def time_major(batch: TensorDictBase) -> TensorDictBase:
    """A collector batch flattened step by step, each step's workers in order: (steps * workers,)."""
    return by_worker(batch).transpose(0, 1).reshape(-1)


class FrameStackReplay:
    """Single-frame rows in `buffer` (a TorchRL buffer over a storage of `capacity` rows, drawing
    `batch_size`), re-stacked into `stacks` (each view's stack key) now and next at sampling; `workers` env
    workers; `max_episode_steps` bounds how many truncated episodes a full buffer can hold. The keys in `whole`
    are views of one picture a step (the map view), not stacks of frames: a row keeps its picture whole, and the
    next picture is its successor's. `n_steps` > 1: each sampled transition looks up to `n_steps` steps ahead in
    its worker's episode (`_ahead`), its reward their sum discounted by `gamma`, its next observation and flags
    those after the last of them, and `steps_to_next_obs` their count, which TorchRL's TD(0) estimator raises
    `gamma` to (n-step returns, Sutton and Barto 7.1)."""

    def __init__(
        self,
        buffer: TensorDictReplayBuffer,
        stacks: list[str],
        capacity: int,
        batch_size: int,
        workers: int,
        max_episode_steps: int,
        whole: tuple[str, ...] = (),
        n_steps: int = 1,
        gamma: float = 0.99,
    ) -> None:
        self.buffer, self.stacks, self.capacity, self.workers = buffer, list(stacks), capacity, workers
        self.n_steps, self.gamma = n_steps, gamma
        self.whole = set(whole)
        self.batch_size = batch_size
        self.written = 0
        self.pending: dict[str, torch.Tensor] = {}
        self.end_slots = capacity // max_episode_steps + workers + 1
        self.end_frames: dict[str, torch.Tensor] = {}
        self.end_rows = torch.full((self.end_slots,), -1, dtype=torch.long)
        self.ends = 0

    def __len__(self) -> int:
        return len(self.buffer)

    def extend(self, batch: TensorDictBase) -> None:
        """Store a collector batch of (workers, steps) or (steps,): one row per worker and step."""
        batch = by_worker(batch)
        if batch.shape[0] != self.workers:
            raise ValueError(f"replay: a batch of {batch.shape[0]} workers for a buffer of {self.workers}")
        steps = time_major(batch).cpu()
        n = steps.numel()
        rows = torch.arange(self.written, self.written + n)
        end_slot = torch.full((n,), -1, dtype=torch.long)
        cut = steps["next", "truncated"].reshape(-1) & ~steps["next", "terminated"].reshape(-1)
        for i in cut.nonzero().reshape(-1).tolist():
            end_slot[i] = self._keep_end_frame(steps[i], int(rows[i]))
        data = {key: self._frame(key, steps[key]) for key in self.stacks}
        data.update(
            action=steps["action"],
            step_count=steps["step_count"].reshape(-1),
            row=rows,
            end_slot=end_slot,
            next={key: steps["next", key] for key in ("reward", *FLAGS)},
        )
        for key in (DEMO_KEY, EXPERT_KEY):
            if key in steps.keys():
                data[key] = steps[key].reshape(-1)
        self.buffer.extend(TensorDict(data, [n]))
        last = batch[:, -1]
        self.pending = {key: self._frame(key, last["next", key]).clone() for key in self.stacks}
        self.written += n

    def _frame(self, key: str, stack: torch.Tensor) -> torch.Tensor:
        """What a row keeps of an observation's `stack`: its newest frame (…, 1, h, w), or a whole view as it is."""
        return stack if key in self.whole else stack[..., -1:, :, :]

    def _unpack(self, key: str, frames: torch.Tensor) -> torch.Tensor:
        """Kept frames (…, 1, h, w) as stack entries (…, h, w); whole views as they are."""
        return frames if key in self.whole else frames.squeeze(-3)

    def _keep_end_frame(self, step: TensorDictBase, row: int) -> int:
        slot = self.ends % self.end_slots
        for key in self.stacks:
            frame = self._frame(key, step["next", key])
            if key not in self.end_frames:
                self.end_frames[key] = torch.zeros(self.end_slots, *frame.shape, dtype=frame.dtype)
            self.end_frames[key][slot] = frame
        self.end_rows[slot] = row
        self.ends += 1
        return slot

    def _history(self, rows: torch.Tensor, step_count: torch.Tensor) -> torch.Tensor:
        """(B, FRAMES) row ids of the frames of each row's observation stack, oldest first (CatFrames
        repeats the episode's first frame until the stack is full)."""
        back = torch.arange(FRAMES - 1, -1, -1)
        return rows.unsqueeze(-1) - torch.minimum(back, step_count.unsqueeze(-1)) * self.workers

    def _stored(self, ids: torch.Tensor) -> torch.Tensor:
        """Whether each row id is still in the storage (not yet overwritten)."""
        return ids >= max(self.written - self.capacity, 0)

    def stackable(self, rows: TensorDictBase) -> torch.Tensor:
        """Whether each stored row's observation stack can be rebuilt (its earlier frames not yet overwritten)."""
        return self._stored(self._history(rows["row"], rows["step_count"])).all(-1)

    def transitions(self, rows: TensorDictBase) -> TensorDictBase:
        """The transitions of stackable stored rows, stacks rebuilt, n-step when `n_steps` > 1."""
        out = self.restack(rows)
        return out if self.n_steps == 1 else self._n_step(rows, out)

    def sample(self) -> TensorDictBase:
        """A batch of transitions with their stacks rebuilt, drawn by the buffer's sampler; rows whose
        history is gone are drawn again."""
        size, parts = self.batch_size, []
        while size > 0:
            rows = self.buffer.sample()
            keep = rows[self.stackable(rows)][:size]
            parts.append(keep)
            size -= keep.numel()
        return self.transitions(torch.cat(parts))

    def _ahead(self, rows: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """For each row, the id of the last step within `n_steps` of it in its worker's episode (it stops at the
        episode's end and at the newest row written), how many steps that is, and their rewards summed with
        discount `gamma`."""
        last, steps = rows["row"].clone(), torch.ones_like(rows["row"])
        rewards = rows["next", "reward"].reshape(-1).clone()
        going = ~rows["next", "done"].reshape(-1)
        for k in range(1, self.n_steps):
            ahead = rows["row"] + k * self.workers
            going &= ahead < self.written
            if not going.any():
                break
            step = self.buffer.storage[ahead[going] % self.capacity]
            last[going], steps[going] = ahead[going], k + 1
            rewards[going] += self.gamma**k * step["next", "reward"].reshape(-1)
            going[going.clone()] = ~step["next", "done"].reshape(-1)
        return last, steps, rewards

    def _n_step(self, rows: TensorDictBase, out: TensorDictBase) -> TensorDictBase:
        """`out` (the rows' 1-step transitions) turned into n-step ones (`_ahead`)."""
        last, steps, rewards = self._ahead(rows)
        after = self.restack(self.buffer.storage[last % self.capacity])
        for key in self.stacks:
            out.set(("next", key), after["next", key])
        for flag in FLAGS:
            out.set(("next", flag), after["next", flag])
        reward = out["next", "reward"]
        out.set(("next", "reward"), rewards.reshape(reward.shape).to(reward.dtype))
        return out.set("steps_to_next_obs", steps.reshape(reward.shape))

    def restack(self, rows: TensorDictBase) -> TensorDictBase:
        """The stacked transitions of stored rows (as `buffer.sample()` or `buffer.storage` returns them)."""
        history = self._history(rows["row"], rows["step_count"])
        storage = self.buffer.storage
        frames = storage[(history % self.capacity).reshape(-1)].reshape(*history.shape)
        out = rows.exclude(*self.stacks, "row", "step_count", "end_slot")
        done = rows["next", "done"].reshape(-1)
        successor = rows["row"] + self.workers
        for key in self.stacks:
            whole = key in self.whole
            stack = rows[key] if whole else frames[key].squeeze(-3)  # (B, FRAMES, h, w), or a whole view
            newest = (stack if whole else stack[:, -1]).clone()  # terminated: never used
            written = ~done & (successor < self.written)
            if written.any():
                newest[written] = self._unpack(key, storage[successor[written] % self.capacity][key])
            waiting = ~done & (successor >= self.written)
            if waiting.any():
                workers = rows["row"][waiting] % self.workers
                newest[waiting] = self._unpack(key, self.pending[key][workers])
            cut = rows["end_slot"] >= 0
            if cut.any():
                slots = rows["end_slot"][cut]
                if not torch.equal(self.end_rows[slots], rows["row"][cut]):
                    raise RuntimeError("replay: a truncated episode's last frame was overwritten")
                newest[cut] = self._unpack(key, self.end_frames[key][slots])
            out.set(key, stack)
            out.set(("next", key), newest if whole else torch.cat([stack[:, 1:], newest.unsqueeze(1)], dim=1))
        return out

    def update_tensordict_priority(self, sample: TensorDictBase) -> None:
        self.buffer.update_tensordict_priority(sample)

    def state_dict(self) -> dict:
        return {
            "written": self.written,
            "pending": self.pending,
            "end_frames": self.end_frames,
            "end_rows": self.end_rows,
            "ends": self.ends,
            "workers": self.workers,
        }

    def dumps(self, path: str | Path) -> None:
        """The buffer (TorchRL's dump) and what lies beside its rows, in one folder."""
        self.buffer.dumps(str(path))
        torch.save(self.state_dict(), Path(path) / STATE_FILE)

    def loads(self, path: str | Path) -> None:
        self.buffer.loads(str(path))
        state = torch.load(Path(path) / STATE_FILE, weights_only=True)
        if state["workers"] != self.workers:
            raise ValueError(f"{path}: saved with {state['workers']} workers, loaded for {self.workers}")
        self.written, self.pending, self.end_frames = state["written"], state["pending"], state["end_frames"]
        self.end_rows, self.ends = state["end_rows"], state["ends"]
