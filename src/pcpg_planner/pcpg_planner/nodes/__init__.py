"""The planner's rclpy nodes: ``PredictorNode`` (``pcpg-predictor``) and ``CorrectorNode``
(``pcpg-corrector``). They read parameters, translate messages and call the core's
``PCPGPlanner.predict`` / ``PCPGPlanner.correct``; no planning happens in a callback."""

__all__: list[str] = []
