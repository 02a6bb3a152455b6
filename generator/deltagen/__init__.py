"""deltagen: a symbolic-to-code model generator for Delta parallel robots.

Stages, each a module, data flowing one way: params (robot description) ->
symbols, geometry -> constraints -> kinematics -> dynamics -> kernels (specs)
-> lowering (CasADi SX) -> emit_c / emit_numpy (templates) -> check.
"""
