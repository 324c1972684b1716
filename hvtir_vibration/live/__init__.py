"""The ROS-free logic of the live nodes: parameters, timing, stale inputs, pairing, health.

Each node in ``hvtir_vibration.nodes`` is a thin rclpy layer over one class here; these
modules never import rclpy, so every decision a node makes is unit-tested without ROS.
"""
