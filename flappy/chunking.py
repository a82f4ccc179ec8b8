"""Action chunking: how many targets a policy predicts per query, and how many of them are flown.

Introduced in notebook 03. A policy maps one state to ``ACTION_CHUNK`` future
targets; a rollout executes the first ``EXECUTE_STEPS`` of them, then queries
the policy again (a receding horizon). The demos are windowed to that length
(:func:`flappy.data.window_chunks`), the policies predict it
(:class:`flappy.policies.BCPolicy`, :class:`flappy.flow.FlowMatchingPolicy`),
:func:`flappy.evaluate.evaluate` executes it, and :mod:`flappy.plots.chunking`
draws it.
"""

ACTION_CHUNK = 20  # targets predicted per policy query
EXECUTE_STEPS = 10  # of those, executed before the policy is queried again
