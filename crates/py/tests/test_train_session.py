"""TrainSession (ask/tell) and FitnessEvaluator against impadm.train, without Ray: the same
parameters and log bit for bit, for any split of a generation over evaluators, and a resumed
session ends where an uninterrupted one does."""

import json

import numpy as np
import pytest

import impadm

from test_train import CONFIG


def drive(session, evaluators, stop_after=None):
    told = 0
    while not session.finished and (stop_after is None or told < stop_after):
        xs = session.ask()
        assert xs.shape[1] == session.dim
        blocks = np.array_split(np.arange(len(xs)), len(evaluators))
        f = np.concatenate([e.evaluate(xs[b]) for e, b in zip(evaluators, blocks) if len(b)])
        session.tell(f)
        told += 1
    return session


def same_training(a, b):
    """Every entry of two impadm.train dicts equal (the weights file up to its source)."""
    assert a.keys() == b.keys()
    for k in a:
        if k == "weights_json":
            wa, wb = json.loads(a[k]), json.loads(b[k])
            wa["provenance"].pop("source"), wb["provenance"].pop("source")
            assert wa == wb
        elif k == "log":
            assert a[k].keys() == b[k].keys()
            for c in a[k]:
                np.testing.assert_array_equal(a[k][c], b[k][c], err_msg=c)
        elif k == "parameters":
            assert a[k].tolist() == b[k].tolist()
        else:
            assert a[k] == b[k], k


def test_ask_tell_equals_train_for_any_split():
    local = impadm.train(CONFIG, seed=5)
    for n in (1, 3):
        evaluators = [impadm.FitnessEvaluator(CONFIG, threads=1) for _ in range(n)]
        s = drive(impadm.TrainSession(CONFIG, seed=5), evaluators)
        r = s.result()
        same_training(local, r)
        assert json.loads(r["weights_json"])["provenance"]["source"] == "impadm.TrainSession (Python)"


def test_resume_continues_to_the_same_result():
    local = impadm.train(CONFIG)
    ev = [impadm.FitnessEvaluator(CONFIG)]
    s = drive(impadm.TrainSession(CONFIG), ev, stop_after=2)
    assert not s.finished and s.generations == 2
    s.ask()  # asked, never told: asked again after the resume
    text = s.checkpoint()
    partial = s.result()
    assert not partial["finished"] and len(partial["log"]["best"]) == 2
    again = drive(impadm.TrainSession.resume(text), ev)
    same_training(local, again.result())


def test_session_errors_name_the_problem():
    s = impadm.TrainSession(CONFIG)
    with pytest.raises(RuntimeError, match="call ask"):
        s.tell(np.zeros(3))
    xs = s.ask()
    with pytest.raises(ValueError, match=f"2 values for the {len(xs)} points"):
        s.tell(np.zeros(2))
    f = np.zeros(len(xs))
    f[1] = np.nan
    with pytest.raises(ValueError, match=r"fitness\[1\] = NaN"):
        s.tell(f)
    with pytest.raises(ValueError, match="not a TrainSession checkpoint"):
        impadm.TrainSession.resume("{}")
    ev = impadm.FitnessEvaluator(CONFIG)
    with pytest.raises(ValueError, match=f"3 columns, the network has {ev.dim} parameters"):
        ev.evaluate(np.zeros((2, 3)))
    with pytest.raises(impadm.ScenarioError, match="optimizer.population"):
        impadm.TrainSession(CONFIG.replace("population = 12", "population = -1"))
    done = drive(impadm.TrainSession(CONFIG), [ev])
    with pytest.raises(RuntimeError, match="has finished"):
        done.ask()


def test_the_sessions_resolved_config_gives_the_same_fitness_normalised():
    """impadm.ray's actors build their set from `session.config` (the resolved TOML): with
    normalised costs too, the training is impadm.train's."""
    cfg = CONFIG.replace("noise_seed = 1", "noise_seed = 1\nnormalise = true")
    local = impadm.train(cfg, seed=2)
    s = impadm.TrainSession(cfg, seed=2)
    same_training(local, drive(s, [impadm.FitnessEvaluator(s.config)]).result())


CMAES = CONFIG.replace('kind = "ga"\npopulation = 12\nmax_generations = 4',
                       'kind = "cmaes"\npopulation = 8\nmax_generations = 5')
TWO_STAGE = CONFIG + """
[refine]
relative = 0.15
absolute = 2.0
[refine.optimizer]
kind = "cmaes"
population = 6
max_generations = 3
"""


@pytest.mark.parametrize("config", [CMAES, TWO_STAGE], ids=["cmaes", "ga-then-cmaes"])
def test_ask_tell_equals_train_for_cmaes_and_two_stages(config):
    assert "cmaes" in config
    local = impadm.train(config, seed=4)
    s = drive(impadm.TrainSession(config, seed=4),
              [impadm.FitnessEvaluator(config), impadm.FitnessEvaluator(config)])
    same_training(local, s.result())
    if config is TWO_STAGE:
        assert set(local["log"]["stage"].tolist()) == {0, 1}
