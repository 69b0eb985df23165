"""
cpg_gait: hip and knee joint references from a central pattern generator.

Three mutually coupled Rayleigh oscillators (knee θ3, hip θ9, knee θ12) after Pina Filho and
Dutra. The modules ``network``, ``harmonic_balance``, ``dynamics``, ``pattern_generator``,
``analysis`` and ``kinematics`` are plain numpy and import nothing from ROS; ``node`` is the
rclpy shell and ``cli`` the offline simulator ``cpg_sim``.
"""
