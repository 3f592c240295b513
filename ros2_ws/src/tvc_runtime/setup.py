from setuptools import find_packages, setup

package_name = 'tvc_runtime'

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
    maintainer='TVC platform maintainers',
    maintainer_email='maintainers@tvc-platform.org',
    description='What every TVC node executable shares: start, spin and shut down one rclpy node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': []},
)
