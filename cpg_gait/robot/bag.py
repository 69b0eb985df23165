"""
rosbag2 recordings (MCAP storage, Jazzy message definitions) of offline runs, without rclpy.

Written with ``rosbags`` (``pip install .[bag]``): its Jazzy typestore gives the message
classes, their CDR serialization and the definitions the bag carries, so that
``ros2 bag play`` replays the file and Foxglove opens it. Plain numbers in, messages out:
``cpg_sim simulate --bag`` and ``cpg_sim walk --bag`` use it.

    with BagWriter('run_bag') as bag:           # a directory: metadata.yaml + run_bag_0.mcap
        bag.add('/joint_states', 'sensor_msgs/msg/JointState')
        bag.write('/joint_states', t, bag.joint_state(t, names, position, velocity))

Every message is stamped with the simulation's time ``t`` [s] (from 0), and the bag's receive
time of each message is that same time.
"""

import math
from pathlib import Path

import numpy as np

#: The ROS distribution whose message definitions the bag carries.
DISTRO = 'ROS2_JAZZY'
#: rosbag2 metadata version Jazzy writes.
BAG_VERSION = 9


class BagError(Exception):
    """A bag that cannot be written (no rosbags, a path that exists, a bad topic)."""


def _rosbags():
    try:
        from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness
        from rosbags.interfaces import QosReliability, QosTime
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores
    except ImportError:
        raise BagError('writing a bag needs rosbags: pip install rosbags '
                       "(or the package's extra: pip install .[bag])") from None
    return {'Qos': Qos, 'QosDurability': QosDurability, 'QosHistory': QosHistory,
            'QosLiveliness': QosLiveliness, 'QosReliability': QosReliability,
            'QosTime': QosTime, 'StoragePlugin': StoragePlugin, 'Writer': Writer,
            'typestore': get_typestore(getattr(Stores, DISTRO))}


def _nanoseconds(t):
    return int(round(t * 1e9))


class BagWriter:
    """
    One rosbag2 directory with MCAP storage; a context manager (closes the bag on exit).

    Parameters
    ----------
    path : str or Path
        The bag directory to create; it must not exist.

    """

    def __init__(self, path):
        self._lib = lib = _rosbags()
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'bag {str(self.path)!r} exists: give a new directory')
        self.typestore = lib['typestore']
        self._types = self.typestore.types
        try:
            self._writer = lib['Writer'](self.path, version=BAG_VERSION,
                                         storage_plugin=lib['StoragePlugin'].MCAP)
            self._writer.open()
        except OSError as err:
            raise BagError(f'cannot write bag {str(self.path)!r}: {err.strerror}') from None
        self._connections = {}
        self.counts = {}

    def __enter__(self):
        """Return the writer."""
        return self

    def __exit__(self, *exc):
        """Close the bag (its metadata is written then)."""
        self.close()

    def close(self):
        """Finish the bag: write the MCAP summary and ``metadata.yaml``."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def _qos(self, latched):
        lib = self._lib
        never = lib['QosTime'](sec=2147483647, nsec=4294967295)  # rmw's "infinite"
        durability = lib['QosDurability'].TRANSIENT_LOCAL if latched \
            else lib['QosDurability'].VOLATILE
        return [lib['Qos'](lib['QosHistory'].KEEP_LAST, 1 if latched else 10,
                           lib['QosReliability'].RELIABLE, durability, never, never,
                           lib['QosLiveliness'].AUTOMATIC, never, False)]

    def add(self, topic, msgtype, latched=False):
        """Add ``topic`` of ``msgtype`` (e.g. ``'sensor_msgs/msg/JointState'``)."""
        if msgtype not in self._types:
            raise BagError(f'{msgtype} is not a {DISTRO} message type')
        self._connections[topic] = (self._writer.add_connection(
            topic, msgtype, typestore=self.typestore,
            offered_qos_profiles=self._qos(latched)), msgtype)
        self.counts[topic] = 0

    def write(self, topic, t, msg):
        """Write ``msg`` on ``topic`` received at simulated time ``t`` [s]."""
        connection, msgtype = self._connections[topic]
        self._writer.write(connection, _nanoseconds(t),
                           self.typestore.serialize_cdr(msg, msgtype))
        self.counts[topic] += 1

    # -- messages --------------------------------------------------------------------------

    def msg(self, msgtype, **fields):
        """Return a message of ``msgtype`` with ``fields``."""
        return self._types[msgtype](**fields)

    def stamp(self, t):
        """Return a ``builtin_interfaces/msg/Time`` of ``t`` [s]."""
        sec, nanosec = divmod(_nanoseconds(t), 1_000_000_000)
        return self.msg('builtin_interfaces/msg/Time', sec=sec, nanosec=nanosec)

    def header(self, t, frame_id=''):
        """Return a ``std_msgs/msg/Header``."""
        return self.msg('std_msgs/msg/Header', stamp=self.stamp(t), frame_id=frame_id)

    def joint_state(self, t, names, position, velocity=(), effort=()):
        """Return a ``sensor_msgs/msg/JointState`` [rad, rad/s, N·m]."""
        return self.msg('sensor_msgs/msg/JointState', header=self.header(t), name=list(names),
                        position=np.asarray(position, np.float64),
                        velocity=np.asarray(velocity, np.float64),
                        effort=np.asarray(effort, np.float64))

    def float64(self, value):
        """Return a ``std_msgs/msg/Float64``."""
        return self.msg('std_msgs/msg/Float64', data=float(value))

    def string(self, text):
        """Return a ``std_msgs/msg/String``."""
        return self.msg('std_msgs/msg/String', data=str(text))

    def clock(self, t):
        """Return a ``rosgraph_msgs/msg/Clock`` of ``t`` [s]."""
        return self.msg('rosgraph_msgs/msg/Clock', clock=self.stamp(t))

    def _planar_pose(self, x, z, pitch):
        point = self.msg('geometry_msgs/msg/Point', x=float(x), y=0.0, z=float(z))
        quaternion = self.msg('geometry_msgs/msg/Quaternion', x=0.0,
                              y=math.sin(0.5 * pitch), z=0.0, w=math.cos(0.5 * pitch))
        return point, quaternion

    def odometry(self, t, x, z, pitch, vx, vz, pitch_rate, frame='odom', child='torso'):
        """Return a ``nav_msgs/msg/Odometry`` of a body in the x-z plane, pitching about y."""
        point, quaternion = self._planar_pose(x, z, pitch)
        vector = self._types['geometry_msgs/msg/Vector3']
        covariance = np.zeros(36, np.float64)
        pose = self.msg('geometry_msgs/msg/PoseWithCovariance', pose=self.msg(
            'geometry_msgs/msg/Pose', position=point, orientation=quaternion),
            covariance=covariance)
        twist = self.msg('geometry_msgs/msg/TwistWithCovariance', twist=self.msg(
            'geometry_msgs/msg/Twist', linear=vector(x=float(vx), y=0.0, z=float(vz)),
            angular=vector(x=0.0, y=float(pitch_rate), z=0.0)), covariance=covariance.copy())
        return self.msg('nav_msgs/msg/Odometry', header=self.header(t, frame),
                        child_frame_id=child, pose=pose, twist=twist)

    def transform(self, t, frame, child, translation, quaternion):
        """Return a ``geometry_msgs/msg/TransformStamped`` (quaternion as w, x, y, z)."""
        w, x, y, z = (float(v) for v in quaternion)
        return self.msg(
            'geometry_msgs/msg/TransformStamped', header=self.header(t, frame),
            child_frame_id=child, transform=self.msg(
                'geometry_msgs/msg/Transform',
                translation=self.msg('geometry_msgs/msg/Vector3',
                                     **dict(zip('xyz', map(float, translation)))),
                rotation=self.msg('geometry_msgs/msg/Quaternion', x=x, y=y, z=z, w=w)))

    def planar_transform(self, t, x, z, pitch, frame='odom', child='torso'):
        """Return the transform of a body in the x-z plane, pitching about y."""
        return self.transform(t, frame, child, (x, 0.0, z),
                              (math.cos(0.5 * pitch), 0.0, math.sin(0.5 * pitch), 0.0))

    def tf_message(self, transforms):
        """Return a ``tf2_msgs/msg/TFMessage`` of TransformStamped messages."""
        return self.msg('tf2_msgs/msg/TFMessage', transforms=list(transforms))


def read_bag(path):
    """
    Return ``{topic: [(receive time [ns], message), ...]}`` of a bag, and its topic types.

    The reading side of the tests and of a user's checks (``rosbags`` again).
    """
    lib = _rosbags()
    from rosbags.rosbag2 import Reader
    messages, types = {}, {}
    with Reader(path) as reader:
        for connection in reader.connections:
            types[connection.topic] = connection.msgtype
            messages.setdefault(connection.topic, [])
        for connection, timestamp, raw in reader.messages():
            messages[connection.topic].append(
                (timestamp, lib['typestore'].deserialize_cdr(raw, connection.msgtype)))
    return messages, types
