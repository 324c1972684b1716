"""The rclpy layer: thin nodes over ``hvtir_vibration.live`` (the only package importing rclpy)."""
