from setuptools import find_packages, setup

package_name = 'ccpp_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ccpp maintainers',
    maintainer_email='ccpp@example.com',
    description='What the ccpp nodes share: the parameter helper and the node main().',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
