"""mse_loss: the mean over batch and chunk, and a clear error when shapes do not match."""

import pytest
import torch
from torch import nn

import flappy as fb


def test_mse_loss_is_the_mean_over_batch_and_chunk():
    policy = fb.BCPolicy()
    s, a = torch.rand(8, 4), torch.rand(8, 20)
    loss = fb.mse_loss(policy, s, a)
    assert loss.ndim == 0 and loss.requires_grad
    assert loss.item() == pytest.approx(((policy(s) - a) ** 2).mean().item())


@pytest.mark.parametrize("shape", [(8, 1, 20), (8, 1)])
def test_mse_loss_names_both_shapes_when_the_prediction_does_not_match_the_chunks(shape):
    policy = lambda s: torch.zeros(shape, requires_grad=True)  # noqa: E731
    with pytest.raises(ValueError, match=rf"predicted shape \({', '.join(map(str, shape))},?\).*\(8, 20\)"):
        fb.mse_loss(policy, torch.rand(8, 4), torch.rand(8, 20))


def test_the_losses_module_knows_nothing_of_flow_matching():
    import flappy.losses

    assert not hasattr(flappy.losses, "flow_matching_loss")
    assert isinstance(fb.BCPolicy(), nn.Module)
