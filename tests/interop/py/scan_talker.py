"""Cyclone DDS publisher of reference LaserScans on rt/scan (sensor QoS).  scan_talker.py COUNT PERIOD_S"""
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic

from common import DOMAIN, SENSOR
from reference import ref_scan
from ros_types import LaserScan_

count = int(sys.argv[1]) if len(sys.argv) > 1 else 50
period = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
dp = DomainParticipant(DOMAIN)
w = DataWriter(dp, Topic(dp, "rt/scan", LaserScan_, qos=SENSOR), qos=SENSOR)
for i in range(count):
    w.write(ref_scan(i))
    time.sleep(period)
print(f"py-scan-talker: sent {count}", flush=True)
