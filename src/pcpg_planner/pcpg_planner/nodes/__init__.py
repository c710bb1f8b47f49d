"""The planner's rclpy nodes: ``PredictorNode`` (``pcpg-predictor``) and ``CorrectorNode``
(``pcpg-corrector``). They read parameters, translate messages and call the core's
``PCPGPlanner.predict`` / ``PCPGPlanner.correct``; no planning happens in a callback.
Both are managed (lifecycle) nodes that configure and activate themselves unless
``autostart`` is false (:mod:`~pcpg_planner.nodes.lifecycle`)."""

__all__: list[str] = []
