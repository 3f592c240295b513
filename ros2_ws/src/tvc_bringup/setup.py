from glob import glob

from setuptools import find_packages, setup

package_name = 'tvc_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
        ('share/' + package_name + '/security', glob('security/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='TVC platform maintainers',
    maintainer_email='maintainers@tvc-platform.org',
    description='Launch files, the graph declaration and configuration of the TVC platform node graph.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'graph = tvc_bringup.launcher:main',
            'composed = tvc_bringup.composed:main',
            'experiment = tvc_bringup.experiments:main',
            'findings = tvc_bringup.findings:main',
            'evaluate = tvc_bringup.evaluate:main',
            'replay = tvc_bringup.replay:main',
            'identify = tvc_bringup.identify:main',
            'policy = tvc_bringup.access_policy:main',
            'keys = tvc_bringup.keys:main',
        ],
    },
)
