# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Fleet runs: one job mapped over many bags, on Dask (``dask.distributed``) or in this process.

* ``discovery``  a bag, a folder of bags or a glob -> the bags
* ``runner``     a picklable function mapped over items, results in input order, failures as one line
* ``keys``       content keys: the bag's bytes + the job's inputs + the package version
* ``record``     a bag's replay as a small picklable record of metrics
* ``cache``      records kept as JSON files by key, so a re-run skips what it already has
* ``replay``     fleet replay: discovery -> keys -> cache -> runner -> records
* ``report``     the fleet's CSV, aggregate statistics and text; ``plots`` its figure

Dask is the optional ``fleet`` extra: nothing here imports it until a cluster is asked for.
"""
