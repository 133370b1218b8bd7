"""Design tools of the autoflight controllers (ROS-free, not part of any flying node).

``inner_loop``     gain-scheduled inner loop from the plant's trim and linearization
                   (``autoflight design-inner-loop``), and the linear closed-loop checks
``autothrust``     autothrust PI gains from the linear speed dynamics
``design_model``   the configured plant (native or JSBSim) as a design model: trim + linearize
``ndi_derivation`` symbolic derivation of the trajectory controller's error dynamics (sympy,
                   offline: not in the project venv) that ``traj_ctrl_node.ndi`` is checked against
"""
