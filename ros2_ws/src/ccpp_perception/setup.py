from glob import glob

from setuptools import find_packages, setup

package_name = 'ccpp_perception'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ccpp maintainers',
    maintainer_email='ccpp@example.com',
    description='Perception of ccpp: ZED point cloud to occupancy grid.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'perception_node = ccpp_perception.perception_node:main',
            'ccpp-perception-bench = ccpp_perception.tools.bench:main',
            'ccpp-transport-bench = ccpp_perception.tools.transport_bench:main',
            'ccpp-perception-scenes = ccpp_perception.tools.real_scenes:main',
            'ccpp-pcd-to-bag = ccpp_perception.tools.pcd_to_bag:main',
        ],
    },
)
