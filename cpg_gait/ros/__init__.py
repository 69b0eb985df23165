"""The rclpy shells: ``cpg_node`` and ``walker_sim`` own timers, parameters and topics."""
